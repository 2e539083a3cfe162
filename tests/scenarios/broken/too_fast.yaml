extends: paper-lab
name: too-fast
humans:
  - id: 1
    motion:
      type: path
      waypoints:
        - {position: [-2, 0], time_s: 1}
        - {position: [2, 0], time_s: 2}
