# Training images of the shipped lighting classifier (docs/lighting-classifier.md):
# the built-in lighting-train scene and light schedules, sampled at 2 frames/s
# (every frame a new random panel level) with four seeds, one dataset each.
#   mhbench generate trackers/reference/data/lighting-train-fit.yaml -o OUT --preset quick --workers 2
name: lighting-train-fit
extends: lighting-train
fps: 2
sweep:
  seeds: [41, 42, 43, 44]
