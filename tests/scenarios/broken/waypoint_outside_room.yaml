extends: paper-lab
name: waypoint-outside
humans:
  - id: 1
    motion:
      type: path
      waypoints:
        - {position: [0, 0]}
        - {position: [3.5, 0]}
