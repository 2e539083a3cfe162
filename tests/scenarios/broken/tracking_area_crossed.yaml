extends: paper-lab
name: bow-tie
tracking_area:
  polygon: [[-2, -2], [2, 2], [2, -2], [-2, 2]]
