# Paper Fig. 15: human-robot interaction. A moving industrial robot occludes
# the humans in some cameras and keeps changing the background.
name: paper-robot
description: An industrial robot arm moves in view, occluding humans and changing the background (paper Fig. 15).
extends: paper-lab
seed: 15
duration_s: 15
occluders:
  - type: robot_arm
    name: robot
    position: [0.9, 0.9]
    links_m: [0.9, 0.8, 0.3]
    motion:
      - {time_s: 0.0, joints_deg: [0, 60, -30, 0]}
      - {time_s: 3.0, joints_deg: [90, 30, -60, 20]}
      - {time_s: 6.0, joints_deg: [180, 70, -20, 0]}
      - {time_s: 9.0, joints_deg: [270, 20, -80, -20]}
      - {time_s: 12.0, joints_deg: [360, 60, -30, 0]}
      - {time_s: 15.0, joints_deg: [420, 45, -45, 10]}
humans:
  - id: 1
    appearance: {upper: "#2874a6", lower: "#1c2833"}
    motion:
      type: path
      enter_at_s: 1.0
      loop: true
      waypoints: [{position: [-2.6, -1.0]}, {position: [-0.4, -1.0]}, {position: [-0.4, 0.8], pause_s: 1.5}, {position: [-1.6, -0.2]}]
      speed_mps: 0.9
  - id: 2
    appearance: {upper: "#cb4335", lower: "#5d6d7e"}
    motion: {type: stand, position: [1.6, -0.4], yaw_deg: 135, enter_at_s: 1.0}
