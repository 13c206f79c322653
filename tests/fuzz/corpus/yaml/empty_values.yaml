e:
null: 1
n: null
t:   ~   # comment
s:
  -
  # comment

  -
  - ~
f: {g: , h: 2}
q: "a
  b"
j: {"k":[1,null,{"m":-1.5e-3}]}
last:
