%YAML:1.0
---
# SeamPilot stereo rig, OpenCV stereo_calib layout: M1 D1 left, M2 D2 right (px)
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 3.2239999999999998e+02, 0., 1000.,
       2.5409999999999999e+02, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -8.0000000000000002e-02, 2.0000000000000000e-02,
       5.0000000000000001e-04, -2.9999999999999997e-04, 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 3.1780000000000001e+02, 0., 1000.,
       2.5730000000000001e+02, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -7.4999999999999997e-02, 1.7999999999999999e-02,
       -4.0000000000000002e-04, 2.0000000000000001e-04, 0. ]
image_width: 640
image_height: 512
