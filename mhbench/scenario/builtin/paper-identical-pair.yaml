# Paper Fig. 12: two targets of exactly the same appearance, walking very close
# in the same direction; the occlusion module has to keep them apart.
name: paper-identical-pair
description: Two identical humans walking close together in the same direction (paper Fig. 12).
extends: paper-lab
seed: 12
duration_s: 15
humans:
  - id: 1
    appearance: {upper: "#6c3483", lower: "#17202a"}
    motion:
      type: path
      enter_at_s: 1.0
      waypoints:
        - {position: [-2.6, -1.2]}
        - {position: [1.6, -1.2]}
        - {position: [1.6, 1.4]}
        - {position: [-1.6, 1.4]}
        - {position: [-1.6, -0.6]}
      speed_mps: 1.0
  - id: 2
    appearance: {same_as: 1}
    motion: {type: side_by_side, partner: 1, offset_m: 0.55, enter_at_s: 1.0}
