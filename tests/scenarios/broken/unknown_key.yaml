extends: paper-lab
name: unknown-key
cameras:
  - name: cam0
    resolutoin: [640, 480]
    intrinsics: {type: fov, hfov_deg: 70}
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0, 0, 0.9]}
