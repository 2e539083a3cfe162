extends: paper-lab
name: late-waypoint
duration_s: 10
humans:
  - id: 1
    motion:
      type: path
      waypoints:
        - {position: [0, 0], time_s: 1}
        - {position: [1, 0], time_s: 30}
