extends: paper-lab
name: exit-first
humans:
  - id: 1
    motion: {type: stand, position: [0, 0], enter_at_s: 5, exit_at_s: 2}
