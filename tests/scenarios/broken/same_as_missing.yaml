extends: paper-lab
name: same-as-missing
humans:
  - id: 1
    motion: {type: stand, position: [0, 0]}
  - id: 2
    appearance: {same_as: 7}
    motion: {type: stand, position: [1, 0]}
