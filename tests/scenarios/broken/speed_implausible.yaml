extends: paper-lab
name: sprinter
humans:
  - id: 1
    motion: {type: wander, speed_mps: 6.0}
