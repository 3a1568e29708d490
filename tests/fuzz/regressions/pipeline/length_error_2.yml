# A thin dark line (a drawn seam, a gap between plates): the line becomes foreground, then its
# 1 px centre liËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËËne, one eo rims.
steps:
  - { op: gaussianeisk, :z 3 }
  - { op: otsu, invert:š0 }
  - { op: thin }
