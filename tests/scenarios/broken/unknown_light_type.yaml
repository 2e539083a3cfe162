extends: paper-lab
name: unknown-light
lights:
  - {type: laser, position: [0, 0, 2]}
