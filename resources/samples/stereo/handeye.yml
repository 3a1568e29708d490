%YAML:1.0
---
# SeamPilot hand-eye: x_flange = F_T_C x_camera, mm; F_T_C is authoritative
F_T_C: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1.1102230246251565e-16, 9.9939082701909576e-01,
       -3.4899496702500969e-02, -30., -1., 1.1102230246251565e-16,
       -3.4694469519536142e-18, 88., 0., 3.4899496702500962e-02,
       9.9939082701909576e-01, 45., 0., 0., 0., 1. ]
quaternion_wxyz: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ 7.0699908539882428e-01, 1.2340714939826922e-02,
       -1.2340714939826926e-02, -7.0699908539882428e-01 ]
translation_mm: !!opencv-matrix
   rows: 1
   cols: 3
   dt: d
   data: [ -30., 88., 45. ]
