extends: paper-lab
name: duplicate-ids
humans:
  - id: 1
    motion: {type: stand, position: [0, 0]}
  - id: 1
    motion: {type: stand, position: [1, 0]}
