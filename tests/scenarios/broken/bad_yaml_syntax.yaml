name: bad-syntax
duration_s: 5
cameras:
  - name: cam0
    resolution: [640, 480
    intrinsics: {type: fov, hfov_deg: 70}
