%YAML:1.0
---
# SeamPilot PSVS parameters (seed 000 eqs. 7-9): a_u a_v u_l0 u_r0 v_0 in px, b l m in mm
image_width: 512
image_height: 512
a_u: 1000.
a_v: 1000.
u_l0: 262.
u_r0: 250.
v_0: 256.
b: 80.
l: 0.
m: 0.
