extends: paper-lab
name: duplicate-key
seed: 1
seed: 2
