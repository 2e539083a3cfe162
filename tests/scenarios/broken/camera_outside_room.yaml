extends: paper-lab
name: camera-outside
cameras:
  - name: cam0
    intrinsics: {type: fov, hfov_deg: 70}
    extrinsics: {type: look_at, position: [-4.0, -2.8, 2.6], look_at: [0, 0, 0.9]}
