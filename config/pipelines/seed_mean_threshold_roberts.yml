# Seed 000 §4 (Fig. 7): mean filter, binary image with threshold T = 175, Roberts edge detector.
# Roberts of a binary image is binary: its edges are the dark-side pixels next to each boundary.
steps:
  - { op: mean, ksize: 3 }
  - { op: threshold, T: 175, invert: 0 }
  - { op: roberts }
