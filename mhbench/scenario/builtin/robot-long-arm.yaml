# Dev: another robot, a taller grey base with a longer two-link arm, near the
# south-east corner. Held out for the person verifier's first model, its
# training data since (docs/reference-tracker.md, "Person verification").
name: robot-long-arm
description: A grey robot with a tall base and a long two-link arm beside two people (dev).
extends: paper-lab
seed: 62
duration_s: 10
occluders:
  - type: robot_arm
    name: long-arm
    position: [1.0, -1.0]
    base_size: [0.7, 0.7, 0.9]
    links_m: [1.1, 1.0]
    link_radius_m: 0.1
    material: {type: color, color: "#8a8d91"}
    motion:
      - {time_s: 0.0, joints_deg: [135, 40, -60]}
      - {time_s: 3.0, joints_deg: [45, 70, -30]}
      - {time_s: 6.0, joints_deg: [-45, 20, -80]}
      - {time_s: 10.0, joints_deg: [-180, 55, -40]}
humans:
  - id: 1
    body: {type: mannequin, height_m: 1.7}
    appearance: {upper: "#2874a6", lower: "#1c2833"}
    motion:
      type: path
      loop: true
      speed_mps: 0.9
      waypoints: [{position: [-1.6, -1.2]}, {position: [0.2, -1.4]}, {position: [0.0, 0.6], pause_s: 1.5}, {position: [-1.4, 1.0]}]
  - id: 2
    body: {type: box, height_m: 1.78, width_m: 0.48, depth_m: 0.32}
    appearance: {upper: "#b9770e", lower: "#5d6d7e"}
    motion: {type: wander, speed_mps: 1.0, start: [0.8, 1.4]}
