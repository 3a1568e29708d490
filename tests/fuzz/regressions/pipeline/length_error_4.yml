%YAML:1.0
---
steps:
  - { : threshold, t: 30 }
ÿÿÿÿÿÿÿÿÿÿÿÿÿÿ