%YAML:1.0
---
# Written by a tool that prints 6 significant digits: tool pointing down (Rx 180 deg), turned
# 30 deg about its axis.
W_T_F: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 8.66025e-01, -5.00000e-01, 0., 4.50000e+02,
           -5.00000e-01, -8.66025e-01, 0., -1.20500e+02,
           0., 0., -1., 3.00250e+02,
           0., 0., 0., 1. ]
