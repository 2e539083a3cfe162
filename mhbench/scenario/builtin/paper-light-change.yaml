# Paper Fig. 14: drastic light changes while humans move: the background
# model has to be updated with targets in the scene (§4.3).
name: paper-light-change
description: Lights switch off, come back, over-expose and flicker while three humans move (paper Fig. 14).
extends: paper-lab
seed: 14
duration_s: 20
lights:
  - {type: area, name: panel-sw, position: [-1.5, -1.5, 2.95], power_w: 100,
     schedule: [{type: switch_off, at_s: 5.0, until_s: 7.0}, {type: saturate, at_s: 11.0, until_s: 13.0, factor: 6.0}]}
  - {type: area, name: panel-se, position: [1.5, -1.5, 2.95], power_w: 100,
     schedule: [{type: switch_off, at_s: 5.0, until_s: 7.0}, {type: saturate, at_s: 11.0, until_s: 13.0, factor: 6.0}]}
  - {type: area, name: panel-ne, position: [1.5, 1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 5.0, to: 0.1, over_s: 0.0}, {type: keyframe, time_s: 7.0, factor: 1.0, interpolation: step},
                {type: flicker, start_s: 16.0, end_s: 17.5, rate_hz: 3.0, low: 0.05}]}
  - {type: area, name: panel-nw, position: [-1.5, 1.5, 2.95], power_w: 100,
     schedule: [{type: dim, at_s: 5.0, to: 0.1, over_s: 0.0}, {type: keyframe, time_s: 7.0, factor: 1.0, interpolation: step},
                {type: flicker, start_s: 16.0, end_s: 17.5, rate_hz: 3.0, low: 0.05}]}
humans:
  - id: 1
    appearance: {upper: "#922b21", lower: "#212f3c"}
    motion: {type: wander, speed_mps: 1.0, enter_at_s: 1.0, start: [-1.2, 0.0]}
  - id: 2
    appearance: {upper: "#1f618d", lower: "#515a5a"}
    motion: {type: wander, speed_mps: 0.8, enter_at_s: 1.0, start: [1.2, 0.5]}
  - id: 3
    appearance: {upper: "#f4d03f", lower: "#4a235a"}
    motion:
      type: path
      enter_at_s: 1.5
      loop: true
      waypoints: [{position: [0.0, -2.6]}, {position: [0.0, 1.6]}, {position: [-1.4, 1.6]}, {position: [-1.4, -1.4]}]
      speed_mps: 0.9
