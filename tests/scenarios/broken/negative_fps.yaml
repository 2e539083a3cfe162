extends: paper-lab
name: negative-fps
fps: -15
