width: 480
height: 360
fx: 0.0
fy: 300.0
cx: 240.0
cy: 180.0
