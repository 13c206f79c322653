width: 480
height: [360
fx: 300
