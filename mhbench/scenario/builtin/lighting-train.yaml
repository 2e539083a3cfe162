# Training images for the lighting classifier (paper §4.1): random light
# levels spanning insufficient, good and saturated lighting, with humans in
# view. `mhbench generate lighting-train` labels every image from its mean V.
name: lighting-train
description: Random light levels over the three classes (insufficient, good, saturated) for the SVM (paper §4.1).
extends: paper-lab
seed: 41
duration_s: 60
lights:
  - {type: area, name: panel-sw, position: [-1.5, -1.5, 2.95], power_w: 100, schedule: [{type: random_levels, every_s: 0.4, low: 0.01, high: 12.0}]}
  - {type: area, name: panel-se, position: [1.5, -1.5, 2.95], power_w: 100, schedule: [{type: random_levels, every_s: 0.4, low: 0.01, high: 12.0}]}
  - {type: area, name: panel-ne, position: [1.5, 1.5, 2.95], power_w: 100, schedule: [{type: random_levels, every_s: 0.4, low: 0.01, high: 12.0}]}
  - {type: area, name: panel-nw, position: [-1.5, 1.5, 2.95], power_w: 100, schedule: [{type: random_levels, every_s: 0.4, low: 0.01, high: 12.0}]}
  - {type: sun, name: window, direction: [0.4, 0.3, -1.0], strength: 0.5, schedule: [{type: random_levels, every_s: 1.3, low: 0.02, high: 10.0}]}
outputs: {lighting_train_per_class: 400}
humans:
  - id: 1
    appearance: {upper: "#af601a", lower: "#283747"}
    motion: {type: wander, speed_mps: 1.0}
  - id: 2
    appearance: {upper: "#5b2c6f", lower: "#7b7d7d"}
    motion: {type: wander, speed_mps: 1.0}
  - id: 3
    appearance: {upper: "#117864", lower: "#1b2631"}
    motion: {type: wander, speed_mps: 1.0}
