# Training data for the person verifier (docs/reference-tracker.md, "Person
# verification"): people of every body type walking among two robot arms and
# two moving boxes, the negatives. A dev scenario: the verifier is fitted on
# it and on paper-robot; the robot scenarios of the `robots` suite are held out.
name: verifier-train
description: People among two robot arms and two moving boxes, to train the person verifier (dev).
extends: paper-lab
seed: 52
duration_s: 12
occluders:
  - type: robot_arm
    name: arm-orange
    position: [-1.0, -1.0]
    links_m: [0.8, 0.7]
    motion:
      - {time_s: 0.0, joints_deg: [0, 50, -40]}
      - {time_s: 4.0, joints_deg: [120, 20, -70]}
      - {time_s: 8.0, joints_deg: [240, 75, -10]}
      - {time_s: 12.0, joints_deg: [330, 35, -55]}
  - type: robot_arm
    name: arm-blue
    position: [1.1, 1.2]
    base_size: [0.4, 0.4, 0.8]
    links_m: [0.7, 0.6, 0.3]
    link_radius_m: 0.06
    material: {type: color, color: "#2e5c8a"}
    motion:
      - {time_s: 0.0, joints_deg: [90, 70, -30, 10]}
      - {time_s: 5.0, joints_deg: [-30, 30, -60, -20]}
      - {time_s: 12.0, joints_deg: [200, 60, -20, 30]}
  - type: moving_box
    name: cart
    size: [0.8, 0.5, 0.9]
    path:
      - {time_s: 0.0, position: [-1.6, 1.4, 0.0], yaw_deg: 0}
      - {time_s: 6.0, position: [0.4, -0.2, 0.0], yaw_deg: -30}
      - {time_s: 12.0, position: [1.5, -1.5, 0.0], yaw_deg: -60}
  - type: moving_box
    name: rack
    size: [0.5, 0.5, 1.4]
    material: {type: color, color: "#6e6e6e"}
    path:
      - {time_s: 0.0, position: [1.5, -0.6, 0.0]}
      - {time_s: 7.0, position: [-0.3, 1.5, 0.0], yaw_deg: 45}
      - {time_s: 12.0, position: [-1.5, 0.2, 0.0], yaw_deg: 90}
humans:
  - id: 1
    body: {type: mannequin, height_m: 1.62}
    appearance: {upper: "#7d3c98", lower: "#212f3d"}
    motion: {type: wander, speed_mps: 0.9, start: [-1.5, 0.5]}
  - id: 2
    body: {type: capsule, height_m: 1.85, width_m: 0.55}
    appearance: {upper: "#d4ac0d", lower: "#566573"}
    motion: {type: wander, speed_mps: 1.1, start: [0.3, 1.6]}
  - id: 3
    body: {type: box, height_m: 1.7, width_m: 0.45, depth_m: 0.3}
    appearance: {upper: "#17a589", lower: "#1b2631"}
    motion: {type: wander, speed_mps: 0.8, start: [1.4, 0.2]}
  - id: 4
    body: {type: mannequin, height_m: 1.9, width_m: 0.52}
    appearance: {upper: "#a04000", lower: "#2e4053"}
    motion: {type: wander, speed_mps: 1.0, start: [-0.2, -1.6], pause_s: [1.0, 3.0]}
