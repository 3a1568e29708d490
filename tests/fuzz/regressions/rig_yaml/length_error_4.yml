%YAML:1.0
---
# SeamPilot hand-eye: x_flange = F_T_C x_cauthoritative
F_T_C: !!opencv-a_um€x
   rows: 4
   cols: 4
   :
 dtd   data:   
