"""Vision and tracking pieces shared by the baselines and the reference tracker.

- `background`: per-camera background model and foreground masks (paper §3.1.1).
- `floor_grid`: floor cells over the tracking area and the human box model
  projected into every camera (§3.1.2, Eq. 1-2).
- `occupancy`: foreground share of every cell's box in every camera, with
  integral images (§3.1.2).
- `detection`: a greedy scan for cells occupied in enough cameras, each
  detection explaining its foreground away (no ghosts, no duplicates).
- `association`: Hungarian matching of detections to tracks with a gate.
- `kalman`: a batched constant-velocity (CWNA) Kalman filter on the floor.
"""

from mhbench.trackers.common.association import Assignment, associate
from mhbench.trackers.common.background import BackgroundModel, ForegroundParams, foreground_mask
from mhbench.trackers.common.detection import DetectionScan, FloorDetections, detect_on_floor
from mhbench.trackers.common.floor_grid import BoxModel, FloorGrid, GridProjection, project_grid
from mhbench.trackers.common.kalman import ConstantVelocityKalman
from mhbench.trackers.common.occupancy import OccupancyMap, occupancy

__all__ = [
    "Assignment",
    "BackgroundModel",
    "BoxModel",
    "ConstantVelocityKalman",
    "DetectionScan",
    "FloorDetections",
    "FloorGrid",
    "ForegroundParams",
    "GridProjection",
    "OccupancyMap",
    "associate",
    "detect_on_floor",
    "foreground_mask",
    "occupancy",
    "project_grid",
]
