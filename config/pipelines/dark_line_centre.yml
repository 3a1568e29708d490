# A thin dark line (a drawn seam, a gap between plates): the line becomes foreground, then its
# 1 px centre line, one edge per seam instead of Canny's two rims.
steps:
  - { op: gaussian, ksize: 3 }
  - { op: otsu, invert: 1 }
  - { op: thin }
