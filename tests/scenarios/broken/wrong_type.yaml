extends: paper-lab
name: wrong-type
fps: fast
