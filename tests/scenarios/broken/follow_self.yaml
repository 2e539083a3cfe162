extends: paper-lab
name: follow-self
humans:
  - id: 3
    motion: {type: follow, target: 3}
