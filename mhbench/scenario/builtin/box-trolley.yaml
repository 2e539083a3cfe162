# Dev: no arm, two moving boxes: a trolley pushed across the lab and a tall
# mobile robot on a loop, among three people. Held out for the person
# verifier's first model, its training data since (docs/reference-tracker.md).
name: box-trolley
description: A trolley and a tall mobile robot moving among three people (dev).
extends: paper-lab
seed: 63
duration_s: 10
occluders:
  - type: moving_box
    name: trolley
    size: [1.0, 0.6, 1.05]
    material: {type: color, color: "#3b6e4f"}
    path:
      - {time_s: 0.0, position: [-1.7, -1.2, 0.0], yaw_deg: 0}
      - {time_s: 5.0, position: [1.6, -0.9, 0.0], yaw_deg: 10}
      - {time_s: 6.0, position: [1.6, -0.9, 0.0], yaw_deg: 100}
      - {time_s: 10.0, position: [1.2, 1.6, 0.0], yaw_deg: 90}
  - type: moving_box
    name: mobile-robot
    size: [0.6, 0.6, 1.3]
    material: {type: color, color: "#d0d3d4"}
    path:
      - {time_s: 0.0, position: [0.6, 1.5, 0.0]}
      - {time_s: 3.0, position: [-0.8, 0.8, 0.0], yaw_deg: 60}
      - {time_s: 6.0, position: [-1.4, -0.4, 0.0], yaw_deg: 120}
      - {time_s: 10.0, position: [0.2, 0.2, 0.0], yaw_deg: 200}
humans:
  - id: 1
    appearance: {upper: "#884ea0", lower: "#212f3d"}
    motion: {type: wander, speed_mps: 1.0, start: [0.2, -1.6]}
  - id: 2
    body: {type: capsule, height_m: 1.6}
    appearance: {upper: "#e67e22", lower: "#2c3e50"}
    motion: {type: wander, speed_mps: 0.9, start: [-1.5, 1.6]}
  - id: 3
    body: {type: mannequin, height_m: 1.88}
    appearance: {upper: "#16a085", lower: "#515a5a"}
    motion: {type: stand, position: [1.5, 0.3], yaw_deg: 200, enter_at_s: 1.0}
