# Paper Fig. 10: five targets moving close to each other, two of them of
# similar appearance, with mutual occlusions in several cameras at once.
name: paper-five-targets
description: Five humans moving close to each other, two of similar appearance (paper Fig. 10).
extends: paper-lab
seed: 10
duration_s: 20
humans:
  - id: 1
    appearance: {upper: "#b3261e", lower: "#1c2541"}
    motion:
      type: path
      enter_at_s: 2.2
      waypoints:
        - {position: [-2.6, -0.4]}
        - {position: [-1.2, -0.4]}
        - {position: [1.2, 0.6]}
        - {position: [1.4, -1.4]}
        - {position: [-1.0, -1.2]}
      speed_mps: 1.0
  - id: 2
    appearance: {upper: "#1f6fb2", lower: "#2b2b2b"}
    motion:
      type: path
      enter_at_s: 1.0
      waypoints:
        - {position: [2.6, 1.0]}
        - {position: [1.2, 1.0]}
        - {position: [-1.0, 0.3]}
        - {position: [0.4, 1.7]}
        - {position: [1.5, 1.5]}
      speed_mps: 1.0
  - id: 3
    appearance: {upper: "#e0c341", lower: "#4a3b2a"}
    motion:
      type: path
      enter_at_s: 2.6
      waypoints:
        - {position: [0.2, -2.6]}
        - {position: [0.2, -1.0]}
        - {position: [-0.2, 1.2]}
        - {position: [1.5, 0.0]}
        - {position: [0.0, -1.5]}
      speed_mps: 0.9
  - id: 4
    # Similar to 3, not identical: a slightly different yellow and brown.
    appearance: {upper: "#d9bb3a", lower: "#503f2d"}
    motion:
      type: follow
      target: 3
      distance_m: 0.9
      enter_at_s: 4.0
  - id: 5
    body: {height_m: 1.62, width_m: 0.45}
    appearance: {upper: "#3f8f3a", lower: "#1e1e1e"}
    motion:
      type: path
      enter_at_s: 1.2
      loop: true
      waypoints:
        - {position: [-0.6, 2.6]}
        - {position: [-0.6, 1.3]}
        - {position: [-1.5, 0.5], pause_s: 1.0}
        - {position: [-1.5, 1.5]}
      speed_mps: 0.8
