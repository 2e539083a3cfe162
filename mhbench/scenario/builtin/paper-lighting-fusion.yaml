# Paper Fig. 13: good lighting, then bad; the colour cue degrades while
# optical flow holds, so the fusion weights must shift.
name: paper-lighting-fusion
description: Good lighting for 8 s, then dim (bad) lighting while humans move (paper Fig. 13).
extends: paper-lab
seed: 13
duration_s: 16
lights:
  - {type: area, name: panel-sw, position: [-1.5, -1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 8.0, to: 0.08, over_s: 1.0}]}
  - {type: area, name: panel-se, position: [1.5, -1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 8.0, to: 0.08, over_s: 1.0}]}
  - {type: area, name: panel-ne, position: [1.5, 1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 8.0, to: 0.08, over_s: 1.0}]}
  - {type: area, name: panel-nw, position: [-1.5, 1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 8.0, to: 0.08, over_s: 1.0}]}
humans:
  - id: 1
    appearance: {upper: "#d35400", lower: "#1b2631"}
    motion: {type: wander, speed_mps: 1.0, enter_at_s: 1.0, start: [-1.0, -1.0]}
  - id: 2
    appearance: {upper: "#1abc9c", lower: "#4d5656"}
    motion: {type: wander, speed_mps: 0.9, enter_at_s: 1.5, start: [1.0, 1.0]}
