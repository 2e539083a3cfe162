"""``occupancy-kalman``: a simple, real multi-camera baseline to compare trackers against.

Per frame: a foreground mask per camera (`common.background`), the
foreground occupancy of a human box standing in every floor cell in every
camera (`common.floor_grid`, `common.occupancy`, in the spirit of POM,
Fleuret et al. 2008, without its generative model), cells occupied in at
least ``min_cameras`` cameras thinned on the ground plane
(`common.detection`), a Hungarian assignment of detections to predicted
tracks within a gate (`common.association`) and a constant-velocity Kalman
filter per track (`common.kalman`). A track is born from an unmatched
detection, confirmed after ``n_init`` consecutive hits (then it gets its
id) and deleted after ``max_misses`` consecutive misses; only confirmed
tracks are reported, coasting on their prediction while missed. No
appearance, no occlusion reasoning: what remains of the paper's tracker is
its detection scan (§3.1.2), which is the point of comparison.
"""

from __future__ import annotations

import numpy as np

from mhbench.errors import UserInputError
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker
from mhbench.trackers.common import (
    BackgroundModel,
    BoxModel,
    ConstantVelocityKalman,
    DetectionScan,
    FloorGrid,
    ForegroundParams,
    associate,
    project_grid,
)

__all__ = ["OccupancyKalmanTracker"]

_FG = ForegroundParams()  # the fg_* parameters' defaults


class OccupancyKalmanTracker(Tracker):
    """Background subtraction, floor-occupancy scan, Hungarian association, Kalman filter.

    Parameters (metres, seconds, pixels; defaults tuned on the quick render
    of ``paper-five-targets``, see ``docs/trackers.md``):

    - ``cell_m``: floor grid spacing; ``margin_m``: the grid reaches this
      far beyond the tracking-area polygon (people are scored while they
      walk in from outside it).
    - ``box_width_m``, ``box_depth_m``, ``box_height_m``: the human box
      model; a target's reported z is ``box_height_m / 2``.
    - ``min_in_view``: share of a cell's box rectangle that must be inside an
      image for that camera to vote on the cell.
    - ``occupancy_threshold``: foreground share of a box rectangle for a
      camera to count the cell as occupied; ``min_cameras``: cameras that
      must agree (paper §3.1.2: 2); ``min_separation_m``: detections closer
      than this are merged (non-maximum suppression); ``explain_scale``:
      a detection explains the pixels of a box this many times as wide and
      deep as the box model (the model is slimmer than a person so that its
      bounding rectangle fits a silhouette); ``min_free``: share of a cell's
      rectangle that must be unexplained for a camera to vote on it
      (`common.detection`); ``max_foreground``: a camera whose mask covers
      more than this share of its image sits the frame out (its reference
      no longer fits the light, e.g. a change that has no plate).
    - ``gate_m``: largest distance between a track's prediction and its
      detection; ``n_init``: consecutive hits that confirm a track;
      ``max_misses``: consecutive misses that delete a confirmed track.
    - ``accel_std``: white-noise acceleration, m/s²; ``meas_std``:
      detection noise, m (Kalman filter).
    - ``fg_min_difference``, ``fg_chroma``, ``fg_dark_ratio``,
      ``fg_bright_ratio``, ``fg_blur_px``, ``fg_open_px``, ``fg_close_px``:
      the foreground test (`ForegroundParams`); ``n_median_frames``:
      frames whose median is the background when the dataset has no plates.

    Deterministic: no randomness; ties are broken by index.
    """

    name = "occupancy-kalman"

    def __init__(
        self,
        cell_m: float = 0.1,
        margin_m: float = 0.6,
        box_width_m: float = 0.3,
        box_depth_m: float = 0.3,
        box_height_m: float = 1.75,
        min_in_view: float = 0.5,
        occupancy_threshold: float = 0.25,
        min_cameras: int = 2,
        min_separation_m: float = 0.5,
        explain_scale: float = 1.4,
        min_free: float = 0.4,
        max_foreground: float = 0.25,
        gate_m: float = 0.6,
        n_init: int = 3,
        max_misses: int = 8,
        accel_std: float = 1.0,
        meas_std: float = 0.1,
        fg_min_difference: float = _FG.min_difference,
        fg_chroma: float = _FG.chroma,
        fg_dark_ratio: float = _FG.dark_ratio,
        fg_bright_ratio: float = _FG.bright_ratio,
        fg_blur_px: int = _FG.blur_px,
        fg_open_px: int = _FG.open_px,
        fg_close_px: int = _FG.close_px,
        n_median_frames: int = 25,
    ) -> None:
        self.cell_m = cell_m
        self.margin_m = margin_m
        self.box_width_m = box_width_m
        self.box_depth_m = box_depth_m
        self.box_height_m = box_height_m
        self.min_in_view = min_in_view
        self.occupancy_threshold = occupancy_threshold
        self.min_cameras = min_cameras
        self.min_separation_m = min_separation_m
        self.explain_scale = explain_scale
        self.min_free = min_free
        self.max_foreground = max_foreground
        self.gate_m = gate_m
        self.n_init = n_init
        self.max_misses = max_misses
        self.accel_std = accel_std
        self.meas_std = meas_std
        self.fg_min_difference = fg_min_difference
        self.fg_chroma = fg_chroma
        self.fg_dark_ratio = fg_dark_ratio
        self.fg_bright_ratio = fg_bright_ratio
        self.fg_blur_px = fg_blur_px
        self.fg_open_px = fg_open_px
        self.fg_close_px = fg_close_px
        self.n_median_frames = n_median_frames

    # ---- set-up

    def _check_params(self) -> None:
        where = "occupancy-kalman"
        if not 0.0 < self.occupancy_threshold <= 1.0:
            raise UserInputError(
                f"{where}: occupancy_threshold must be in (0, 1], got {self.occupancy_threshold!r}"
            )
        for name in ("min_cameras", "n_init", "max_misses", "n_median_frames"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UserInputError(f"{where}: {name} must be an int >= 1, got {value!r}")
        if not 0.0 < self.max_foreground <= 1.0:
            raise UserInputError(
                f"{where}: max_foreground must be in (0, 1], got {self.max_foreground!r}"
            )
        if not 0.0 < self.explain_scale <= 3.0:
            raise UserInputError(
                f"{where}: explain_scale must be in (0, 3], got {self.explain_scale!r}"
            )
        for name in ("gate_m", "min_separation_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise UserInputError(f"{where}: {name} must be a positive number, got {value!r}")

    def reset(self, scene: SceneInfo) -> None:
        self._check_params()
        if not scene.tracking_area:
            raise UserInputError(
                "occupancy-kalman: the scene has no tracking_area polygon (scenario.yaml "
                "tracking_area.polygon); the floor scan needs one"
            )
        if not scene.cameras:
            raise UserInputError("occupancy-kalman: the scene has no cameras")
        self.box_ = BoxModel(self.box_width_m, self.box_depth_m, self.box_height_m)
        self.grid_ = FloorGrid.over(scene.tracking_area, self.cell_m, self.margin_m)
        self.projection_ = project_grid(self.grid_, self.box_, scene.cameras, self.min_in_view)
        slim = BoxModel(
            self.box_width_m * self.explain_scale,
            self.box_depth_m * self.explain_scale,
            self.box_height_m,
        )
        self.explained_ = project_grid(self.grid_, slim, scene.cameras, 0.0)
        self.scan_ = DetectionScan.from_attributes(
            self, self.projection_, self.grid_, self.explained_
        )
        fg = ForegroundParams.from_attributes(self)
        self.camera_names_ = tuple(c.name for c in scene.cameras)
        self.backgrounds_ = [
            BackgroundModel(
                scene.backgrounds.get(name), n_median_frames=self.n_median_frames, params=fg
            )
            for name in self.camera_names_
        ]
        self.kf_ = ConstantVelocityKalman(
            dt=1.0 / scene.fps, accel_std=self.accel_std, meas_std=self.meas_std
        )
        self.x_ = np.zeros((0, 4))
        self.P_ = np.zeros((0, 4, 4))
        self.hits_ = np.zeros(0, dtype=np.int64)
        self.misses_ = np.zeros(0, dtype=np.int64)
        self.ids_ = np.zeros(0, dtype=np.int64)  # -1 while tentative
        self.score_ = np.zeros(0)
        self.next_id_ = 0

    # ---- per frame

    def foreground(self, frame: MultiViewFrame) -> list[np.ndarray]:
        """The (H, W) uint8 foreground masks of ``frame``, one per camera, in calibration order."""
        missing = [n for n in self.camera_names_ if n not in frame.images]
        if missing:
            raise UserInputError(
                f"occupancy-kalman: frame {frame.index} has no image of camera(s) {missing}"
            )
        return [
            bg.apply(frame.images[n])
            for bg, n in zip(self.backgrounds_, self.camera_names_, strict=True)
        ]

    def _keep(self, keep: np.ndarray) -> None:
        self.x_, self.P_ = self.x_[keep], self.P_[keep]
        self.hits_, self.misses_ = self.hits_[keep], self.misses_[keep]
        self.ids_, self.score_ = self.ids_[keep], self.score_[keep]

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        masks = self.foreground(frame)
        # A camera whose mask is mostly foreground sees a light its reference does not fit.
        untrusted = [np.full_like(m, m.mean() > self.max_foreground) for m in masks]
        det = self.scan_(masks, excluded=untrusted)
        if len(self.x_):
            self.x_, self.P_ = self.kf_.predict(self.x_, self.P_)
        a = associate(self.x_[:, :2], det.xy, self.gate_m)
        t, d = a.matches[:, 0], a.matches[:, 1]
        if len(t):
            self.x_[t], self.P_[t] = self.kf_.update(self.x_[t], self.P_[t], det.xy[d])
            self.score_[t] = det.score[d]
        self.hits_[t] += 1
        self.misses_[t] = 0
        self.misses_[a.unmatched_tracks] += 1
        tentative = self.ids_ < 0
        self._keep(np.where(tentative, self.misses_ == 0, self.misses_ <= self.max_misses))
        new = a.unmatched_detections
        if len(new) and len(self.x_):  # not on top of a track that took another detection
            gap = np.hypot(*(det.xy[new][:, None, :] - self.x_[None, :, :2]).transpose(2, 0, 1))
            new = new[gap.min(axis=1) >= self.min_separation_m]
        if len(new):
            x, P = self.kf_.initiate(det.xy[new])
            n = len(new)
            self.x_, self.P_ = np.vstack([self.x_, x]), np.concatenate([self.P_, P])
            self.hits_ = np.concatenate([self.hits_, np.ones(n, dtype=np.int64)])
            self.misses_ = np.concatenate([self.misses_, np.zeros(n, dtype=np.int64)])
            self.ids_ = np.concatenate([self.ids_, np.full(n, -1, dtype=np.int64)])
            self.score_ = np.concatenate([self.score_, det.score[new]])
        for i in np.flatnonzero((self.ids_ < 0) & (self.hits_ >= self.n_init)):
            self.ids_[i] = self.next_id_
            self.next_id_ += 1
        z = self.box_.centre_z
        return [
            TrackedTarget(
                int(self.ids_[i]),
                float(self.x_[i, 0]),
                float(self.x_[i, 1]),
                z,
                float(self.score_[i]),
            )
            for i in np.argsort(self.ids_, kind="stable")
            if self.ids_[i] >= 0
        ]
