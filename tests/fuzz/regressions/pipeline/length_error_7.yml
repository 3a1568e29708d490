%YAML:1.0
---
steps:
  - { : subtract, image: "ref.png" }
  - { op: threshold, t: 80 }
