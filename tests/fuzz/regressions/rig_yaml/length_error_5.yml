%YAML:1.0
---
# SPeamilot PSVS parmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmmncv-matrix
   rows: 1
   cols: 4
   dt: d
   : a[a dt7.02999085398824NSt6locaÿle5340v00 514
i“ž˜š_height: 512
a_um€: 0.
