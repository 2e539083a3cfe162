# Held out (the `robots` suite): two arms of other sizes and colours than any
# the verifier was fitted on, at other places, with three people.
name: robot-two-arms
description: Two robot arms, a tall dark one and a short yellow one, among three people (held out).
extends: paper-lab
seed: 71
duration_s: 10
occluders:
  - type: robot_arm
    name: dark-arm
    position: [-1.0, 0.6]
    base_size: [0.45, 0.45, 0.7]
    links_m: [0.8, 0.6, 0.35]
    link_radius_m: 0.07
    material: {type: color, color: "#4a4a4a"}
    motion:
      - {time_s: 0.0, joints_deg: [-90, 55, -35, 10]}
      - {time_s: 3.5, joints_deg: [20, 30, -65, -10]}
      - {time_s: 7.0, joints_deg: [140, 70, -25, 20]}
      - {time_s: 10.0, joints_deg: [260, 40, -50, 0]}
  - type: robot_arm
    name: yellow-arm
    position: [1.2, -1.1]
    base_size: [0.6, 0.6, 0.5]
    links_m: [0.7, 0.7]
    link_radius_m: 0.09
    material: {type: color, color: "#e8c000"}
    motion:
      - {time_s: 0.0, joints_deg: [60, 35, -55]}
      - {time_s: 5.0, joints_deg: [200, 65, -20]}
      - {time_s: 10.0, joints_deg: [330, 25, -70]}
humans:
  - id: 1
    body: {type: mannequin, height_m: 1.66}
    appearance: {upper: "#5d6d7e", lower: "#1b2631"}
    motion:
      type: path
      loop: true
      speed_mps: 1.0
      waypoints: [{position: [-1.7, -1.6]}, {position: [0.3, -0.4]}, {position: [1.6, 1.2], pause_s: 1.0}, {position: [0.0, 1.6]}]
  - id: 2
    body: {type: capsule, height_m: 1.74}
    appearance: {upper: "#a93226", lower: "#212f3d"}
    motion: {type: wander, speed_mps: 0.9, start: [1.5, 0.5], enter_at_s: 1.0}
  - id: 3
    body: {type: box, height_m: 1.82, width_m: 0.5, depth_m: 0.3}
    appearance: {upper: "#1e8449", lower: "#6e2c00"}
    motion: {type: stand, position: [-0.3, -1.6], yaw_deg: 80, enter_at_s: 2.0}
