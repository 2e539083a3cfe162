extends: paper-lab
name: bad-color
humans:
  - id: 1
    appearance: {upper: "#12zz45", lower: [0.1, 0.1, 0.1]}
    motion: {type: stand, position: [0, 0]}
