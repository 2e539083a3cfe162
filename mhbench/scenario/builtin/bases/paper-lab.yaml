# The lab of paper §5.1: about 6 x 6 m, four calibrated cameras high in the
# corners looking at the centre, 640x480 at 15 fps, ceiling panels.
# Scenarios say `extends: paper-lab` and add humans, lights and occluders.
name: paper-lab
description: The paper's lab, without targets.
seed: 0
duration_s: 10
fps: 15
room:
  size: [6.0, 6.0, 3.0]
  floor: {type: checker, colors: ["#8c8a86", "#5e5c58"], square_m: 0.5}
  walls: {type: color, color: "#c8c2b8"}
  furniture:
    - {type: table, name: table, position: [0.0, 2.45], yaw_deg: 0}
    - {type: shelf, name: shelf, position: [2.7, -0.8], yaw_deg: 90}
    - {type: cabinet, name: cabinet, position: [-2.6, 1.6]}
tracking_area:
  polygon: [[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]]
cameras:
  # Intrinsics as a real calibration gives them: fx != fy, off-centre principal points.
  - name: cam0
    resolution: [640, 480]
    intrinsics: {type: pinhole, fx: 421.3, fy: 419.8, cx: 322.1, cy: 241.7}
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam1
    resolution: [640, 480]
    intrinsics: {type: pinhole, fx: 418.9, fy: 420.6, cx: 317.4, cy: 238.2}
    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam2
    resolution: [640, 480]
    intrinsics: {type: pinhole, fx: 420.2, fy: 421.5, cx: 320.8, cy: 243.9}
    extrinsics: {type: look_at, position: [2.8, 2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam3
    resolution: [640, 480]
    intrinsics: {type: pinhole, fx: 422.7, fy: 419.1, cx: 318.6, cy: 236.5}
    extrinsics: {type: look_at, position: [-2.8, 2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
lights:
  - {type: area, name: panel-sw, position: [-1.5, -1.5, 2.95], size: [1.2, 0.6], power_w: 100}
  - {type: area, name: panel-se, position: [1.5, -1.5, 2.95], size: [1.2, 0.6], power_w: 100}
  - {type: area, name: panel-ne, position: [1.5, 1.5, 2.95], size: [1.2, 0.6], power_w: 100}
  - {type: area, name: panel-nw, position: [-1.5, 1.5, 2.95], size: [1.2, 0.6], power_w: 100}
render: {engine: cycles, samples: 4, max_bounces: 0, denoise: false}
