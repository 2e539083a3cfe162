# A tiny scene for the zero-error checks: box bodies (their model is exactly
# a box), emissive markers at known points, three cameras (one with lens
# distortion), instance masks written. No lights and black surfaces, so the
# markers are the only thing the colour images show (the instance pass does
# not depend on light).
name: zero-error
extends: smoke
duration_s: 0.6
cameras:
  - name: cam0
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 105.3, fy: 98.9, cx: 83.6, cy: 57.2}
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam1
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 101.7, fy: 109.2, cx: 77.3, cy: 62.6}
    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam2
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 104.0, fy: 104.5, cx: 80.9, cy: 59.1}
    distortion: [-0.21, 0.05, 0.0012, -0.0008, 0.0]
    extrinsics: {type: look_at, position: [2.8, 2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
humans:
  - id: 1
    body: {type: box}
    appearance: {upper: "#d8c050", lower: "#1f2f5f"}
    motion:
      type: path
      waypoints: [{position: [-1.0, -0.5]}, {position: [0.2, 0.5]}]
      speed_mps: 1.4
  - id: 7
    body: {type: box, height_m: 1.6, width_m: 0.45}
    appearance: {upper: "#2e8b57", lower: "#3b3b3b"}
    motion:
      type: path
      waypoints: [{position: [1.0, -0.6]}, {position: [-0.2, 0.4]}]
      speed_mps: 1.2
markers:
  - {position: [0.8, 0.9, 1.2], radius_m: 0.1, color: "#ff0000", strength: 0.8}
  - {position: [-1.0, 1.1, 0.4], radius_m: 0.1, color: "#ff0000", strength: 0.8}
  - {position: [1.3, -1.5, 1.9], radius_m: 0.1, color: "#ff0000", strength: 0.8}
room:
  floor: {type: color, color: "#000000"}
  walls: {type: color, color: "#000000"}
lights: []
render: {samples: 16}
outputs: {instance_masks: true, depth: true, background: false}
