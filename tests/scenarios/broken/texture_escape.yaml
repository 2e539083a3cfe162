extends: paper-lab
name: texture-escape
room:
  floor: {type: texture, path: ../../secret/floor.png}
