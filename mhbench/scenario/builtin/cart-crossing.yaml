# Held out (the `robots` suite): a low wide cart and a tall column robot
# crossing the lab in other directions and sizes than in any scenario the
# verifier was fitted on, with three people.
name: cart-crossing
description: A wide cart and a tall column robot crossing the lab among three people (held out).
extends: paper-lab
seed: 72
duration_s: 10
occluders:
  - type: moving_box
    name: cart
    size: [1.2, 0.7, 0.95]
    material: {type: color, color: "#2e4a8a"}
    path:
      - {time_s: 0.0, position: [1.6, 1.5, 0.0], yaw_deg: 90}
      - {time_s: 4.0, position: [1.5, -1.2, 0.0], yaw_deg: 90}
      - {time_s: 5.0, position: [1.5, -1.2, 0.0], yaw_deg: 180}
      - {time_s: 10.0, position: [-1.5, -1.4, 0.0], yaw_deg: 180}
  - type: moving_box
    name: column-robot
    size: [0.5, 0.5, 1.55]
    material: {type: color, color: "#b03a2e"}
    path:
      - {time_s: 0.0, position: [-1.6, 1.4, 0.0]}
      - {time_s: 5.0, position: [0.2, 0.0, 0.0], yaw_deg: 30}
      - {time_s: 10.0, position: [-1.2, -0.2, 0.0], yaw_deg: 60}
humans:
  - id: 1
    body: {type: mannequin, height_m: 1.78}
    appearance: {upper: "#f4d03f", lower: "#1c2833"}
    motion: {type: wander, speed_mps: 1.0, start: [-0.2, 1.6]}
  - id: 2
    body: {type: mannequin, height_m: 1.58, width_m: 0.44}
    appearance: {upper: "#8e44ad", lower: "#7b7d7d"}
    motion:
      type: path
      loop: true
      speed_mps: 0.8
      waypoints: [{position: [-1.6, -0.8]}, {position: [0.6, 0.9], pause_s: 1.5}, {position: [0.9, -0.6]}]
  - id: 3
    body: {type: capsule, height_m: 1.9, width_m: 0.52}
    appearance: {upper: "#148f77", lower: "#4d5656"}
    motion: {type: stand, position: [0.4, 1.7], yaw_deg: 270, enter_at_s: 1.5}
