extends: paper-lab
name: texture-absolute
humans:
  - id: 1
    appearance: {texture: /etc/passwd}
    motion: {type: stand, position: [0, 0]}
