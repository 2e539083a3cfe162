extends: paper-lab
name: look-at-itself
cameras:
  - name: cam0
    intrinsics: {type: fov, hfov_deg: 70}
    extrinsics: {type: look_at, position: [1, 1, 2], look_at: [1, 1, 2]}
