extends: paper-lab
name: calibration-missing
cameras:
  - from_file: calib/cam9.yml
