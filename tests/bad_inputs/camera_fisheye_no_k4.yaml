# A fisheye camera file without its last coefficient (k4).
model: kannala_brandt
width: 480
height: 360
fx: 300.0
fy: 300.0
cx: 239.5
cy: 179.5
k1: 0.02
k2: -0.005
k3: 0.001
