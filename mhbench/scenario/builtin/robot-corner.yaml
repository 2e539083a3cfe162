# Dev: the paper's arm in another corner of the lab, on another schedule, with
# three people. Held out for the person verifier's first model, its training
# data since (docs/reference-tracker.md, "Person verification").
name: robot-corner
description: The paper's robot arm in another corner, three people walking past it (dev).
extends: paper-lab
seed: 61
duration_s: 10
occluders:
  - type: robot_arm
    name: robot
    position: [-1.1, 1.0]
    links_m: [0.9, 0.8, 0.3]
    motion:
      - {time_s: 0.0, joints_deg: [180, 45, -45, 0]}
      - {time_s: 2.5, joints_deg: [100, 70, -20, 15]}
      - {time_s: 5.0, joints_deg: [10, 25, -70, -15]}
      - {time_s: 7.5, joints_deg: [-60, 55, -35, 0]}
      - {time_s: 10.0, joints_deg: [60, 40, -50, 20]}
humans:
  - id: 1
    appearance: {upper: "#1f618d", lower: "#17202a"}
    motion:
      type: path
      loop: true
      speed_mps: 1.0
      waypoints: [{position: [1.6, -1.6]}, {position: [-0.2, -0.2]}, {position: [-0.3, 1.7], pause_s: 1.0}, {position: [1.5, 0.8]}]
  - id: 2
    body: {type: capsule, height_m: 1.68}
    appearance: {upper: "#c0392b", lower: "#4d5656"}
    motion: {type: stand, position: [-1.6, -0.6], yaw_deg: 30, enter_at_s: 0.5}
  - id: 3
    body: {type: mannequin, height_m: 1.82}
    appearance: {upper: "#27ae60", lower: "#34495e"}
    motion: {type: wander, speed_mps: 0.8, start: [1.2, 1.4], enter_at_s: 2.0}
