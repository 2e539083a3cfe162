# Paper Fig. 11: three humans on planned paths through the lab.
name: paper-lab-three
description: Three humans on planned, timed paths (paper Fig. 11).
extends: paper-lab
seed: 11
duration_s: 20
humans:
  - id: 1
    appearance: {upper: "#c0392b", lower: "#2c3e50"}
    motion:
      type: path
      enter_at_s: 1.0
      waypoints:
        - {position: [-2.6, -1.5], time_s: 1.0}
        - {position: [1.5, -1.5], time_s: 5.0}
        - {position: [1.5, 1.5], time_s: 9.0}
        - {position: [-1.5, 1.5], time_s: 13.0}
        - {position: [-1.5, -1.0], time_s: 16.5}
  - id: 2
    appearance: {upper: "#2980b9", lower: "#7f8c8d"}
    motion:
      type: path
      enter_at_s: 1.5
      waypoints:
        - {position: [2.6, 0.0], time_s: 1.5}
        - {position: [-1.5, 0.0], time_s: 6.0}
        - {position: [0.0, 1.8], time_s: 9.0}
        - {position: [0.0, -1.8], time_s: 13.0}
        - {position: [1.5, 0.5], time_s: 16.0}
  - id: 3
    body: {type: mannequin, height_m: 1.68}
    appearance: {upper: "#27ae60", lower: "#34495e"}
    motion:
      type: path
      enter_at_s: 2.0
      waypoints:
        - {position: [0.5, 2.6], time_s: 2.0}
        - {position: [0.5, -1.0], time_s: 6.0}
        - {position: [-1.6, -1.6], time_s: 8.5, pause_s: 2.0}
        - {position: [1.2, 1.0], time_s: 14.0}
