extends: paper-lab
name: sweep-humans
humans:
  - id: 1
    motion: {type: stand, position: [0, 0]}
sweep:
  n_humans: [1, 4]
