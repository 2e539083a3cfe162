extends: paper-lab
name: unknown-motion
humans:
  - id: 1
    motion: {type: wandr, speed_mps: 1.0}
