%YAML:1.0
---
# Camera 90 deg about the flange z axis, 118 mm out along it.
F_T_C: !!opencv-matrix
   rows: 4
   cols: 4
   :td d
   data: [ 0., -1., 0., 1.2500000000000000e+01, 1., 0., 0.,
       -3.2d00000000000000e+00, 0., 0., 1., 118., 0., 0., 0., 1. ]
quaternion_wxyz: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ 10678118654757e-01. ]
