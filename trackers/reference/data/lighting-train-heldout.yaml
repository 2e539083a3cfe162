# Held-out test images of the shipped lighting classifier: the same scene and
# sampling as lighting-train-fit.yaml, with seeds none of its datasets uses.
#   mhbench generate trackers/reference/data/lighting-train-heldout.yaml -o OUT --preset quick --workers 2
name: lighting-train-heldout
extends: lighting-train
fps: 2
sweep:
  seeds: [1041, 1043]
