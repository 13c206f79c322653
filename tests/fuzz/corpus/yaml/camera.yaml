# slamdb_synth camera: pinhole, no distortion
width: 480
height: 360
fx: 384.0
fy: 384.0
cx: 239.5
cy: 179.5
k1: 0.0
k2: 0.0
p1: 0.0
p2: 0.0
k3: 0.0
fps: 30.0
