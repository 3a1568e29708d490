%YAML:1.0
---
# Example PSVS rig (illustrative values, not a real calibration): px and mm.
image_width: 640
image_height: 480
a_u: 8.2050000000000000e+02
a_v: 8.1825000000000000e+02
u_l0: 3.0540000000000000e+02
u_r0: 3.3460000000000000e+02
v_0: 2.4180000000000000e+02
b: 60.
l: 8.0000000000000004e-01
m: 1.2
