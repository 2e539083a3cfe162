extends: paper-lab
name: bad-distortion
cameras:
  - name: cam0
    intrinsics: {type: fov, hfov_deg: 70}
    distortion: [0.1, -0.05, 0.001]
    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0, 0, 0.9]}
