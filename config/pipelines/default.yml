# Default pipeline for the bundled sample images (docs/pipeline.md): light smoothing, then
# Canny's 1 px wide binary edges, which suit both step edges and the rims of dark-line seams.
steps:
  - { op: gaussian, ksize: 5, sigma: 1.2 }
  - { op: canny, low: 40, high: 120 }
