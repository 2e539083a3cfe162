# Small enough to render in tests: 2 cameras at 160x120, 2 humans, 1 second.
name: smoke
description: Two cameras, two humans crossing, one second; for tests.
extends: paper-lab
duration_s: 1.0
cameras:
  - name: cam0
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 105.3, fy: 104.9, cx: 80.6, cy: 60.2}
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
  - name: cam1
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 104.7, fy: 105.2, cx: 79.3, cy: 59.6}
    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}
humans:
  - id: 1
    body: {type: box}
    appearance: {upper: "#b22222", lower: "#1f2f5f"}
    motion:
      type: path
      waypoints: [{position: [-1.0, -0.5]}, {position: [0.2, 0.5]}]
      speed_mps: 1.4
  - id: 2
    body: {type: capsule, height_m: 1.65}
    appearance: {upper: "#2e8b57", lower: "#3b3b3b"}
    motion:
      type: path
      waypoints: [{position: [1.0, -0.6]}, {position: [0.7, 0.8]}]
      speed_mps: 1.4
