extends: paper-lab
name: principal-point
cameras:
  - name: cam0
    resolution: [640, 480]
    intrinsics: {type: pinhole, fx: 420, fy: 420, cx: 700, cy: 240}
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0, 0, 0.9]}
