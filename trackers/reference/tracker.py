"""``reference``: the paper's tracker (Fig. 1) assembled from its modules.

Per frame, for the C cameras:

1. foreground masks (``common.background``, §3.1.1) and pre-processing:
   HSV and optical flow (`preprocess`);
2. per camera the binned H-S image (`appearance.BinnedImage`) and the motion
   integral (`likelihood.MotionIntegral`), both over foreground pixels
   unless ``foreground_cues`` is off;
3. for the tracked targets: predict every filter (Eq. 4), run the occlusion
   test at the predicted estimates (Eq. 1-3), weigh the particles with the
   fused colour and flow likelihoods (Eq. 5-9), estimate (Eq. 10), resample;
   then update each reference histogram from the views the target is seen
   in unoccluded (§3.1.3);
4. on-line detection (§3.1.2, ``common.detection``): detections near a
   target support it; a target without support for ``max_misses`` frames
   is dropped, and so is the younger of two targets closer than
   ``min_separation_m``; detections far from every target become
   candidates, and a candidate seen ``n_init`` frames in a row becomes a new
   target, with reference histograms from its unoccluded views.

The modality weights of Eq. 9 come from the rule bank of §4.4 when
``fusion_rules`` is on: the colour cue is usable where the lighting
classifier (§4.1-4.2, `lighting`, when ``lighting_model`` is given) says
``good`` in most of the target's visible views; the flow cue is usable when
the target moves faster than ``flow_min_speed`` and no target within
``flow_min_distance`` moves in nearly the same direction. The paper prints
no weights for its rules; the defaults are ``fusion_weights``. When both
cues are unusable the paper declares the target lost; here the filter keeps
the colour cue and the detection support decides (a person standing still
in bad light is not dropped). With ``fusion_rules`` off the weights are
``w_colour`` and ``w_flow``.

Ablations: ``flow="none"`` or ``w_flow=0`` (no flow), ``occlusion="off"``
(every view in frame weighs 1 and updates the appearance), ``appearance_rate
= 0`` (references frozen at detection), ``foreground_cues=False``,
``histogram_parts=1`` (the paper's single histogram), ``likelihood_form
="paper_log"`` (Eq. 6 as printed), ``fusion="sum"`` (Eq. 9 as printed),
``smoothing=1`` (no output smoothing).

Measured with ``benchmarks/reference_modules.py --section tracker
--ablations --tracker-params '{"histogram_scale": 0.5}'`` on
``paper-five-targets`` (320x240, 300 frames; no lighting model)::

    variant                          MOTA   IDF1  IDSW  RMSE x  RMSE y
    reference (defaults)            0.888  0.883     9   0.136   0.174
    no flow                         0.900  0.883     9   0.178   0.168
    no occlusion test               0.829  0.803     6   0.164   0.173
    references frozen at detection  0.827  0.632    19   0.108   0.158
    one histogram per view          0.864  0.806    12   0.140   0.148
    no foreground in the cues       0.803  0.710    16   0.173   0.295
    printed Eq. 6                   0.783  0.710    14   0.171   0.229
    printed Eq. 9 (sum)             0.834  0.830    17   0.166   0.227

The ``occupancy-kalman`` baseline scores MOTA 0.919, IDF1 0.907 on the same
sequence: this first assembly does not beat it yet. At 640x480 (4 cameras,
4 targets, 1000 particles) a frame cost 63 ms of CPU (112 ms wall while
other jobs kept the two cores busy); of that time the foreground masks take
about 40% and the detection scan about 20% (cProfile).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mhbench.errors import UserInputError
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker

__all__ = ["ReferenceTracker"]

_OCCLUSION = ("hull", "obb", "aabb", "off")


class ReferenceTracker(Tracker):
    """The paper's real-time 3D multiple-human tracker (Nair et al. 2012).

    Parameters (metres, seconds, pixels):

    - ``particles``: the global particle budget, shared evenly (§3);
      ``seed``: seed of every random choice.
    - ``box_width_m``, ``box_depth_m``, ``box_height_m``: the target box
      (§3); the box centre is at half the height.
    - ``cell_m``, ``margin_m``, ``min_in_view``, ``occupancy_threshold``,
      ``min_cameras``, ``min_separation_m``, ``detect_box_m``,
      ``explain_scale``, ``min_free``: the detection scan (§3.1.2, see
      ``occupancy-kalman``, which shares it); ``gate_m``: a detection within
      this distance supports a target; ``n_init``: frames in a row a
      candidate needs to become a target; ``max_misses``: frames without
      support after which a target is dropped.
    - ``flow``: ``dis``, ``farneback`` or ``none``; ``flow_scale``: its
      resolution (`preprocess.FlowConfig`).
    - ``histogram_bins``: (hue, saturation) bins; ``histogram_parts``: bands
      per region; ``histogram_scale``: grid of the histograms and motion
      integrals; ``foreground_cues``: histograms and flow means over
      foreground pixels (background in one extra bin).
    - ``appearance_rate``: reference update rate; ``min_visible``: visible
      fraction a view needs to update a reference or give the first one.
    - ``occlusion``: region of the occlusion test (``hull``, ``obb``,
      ``aabb``) or ``off``.
    - ``colour_lambda``, ``flow_lambda``, ``likelihood_form``, ``fusion``:
      `likelihood.LikelihoodConfig`; ``w_colour``, ``w_flow``: fixed Eq. 9
      weights when ``fusion_rules`` is off.
    - ``fusion_rules``, ``fusion_weights``: the §4.4 rule bank, as
      ``((colour good, flow good), (good, bad), (bad, good), (bad, bad))``
      -> (w_colour, w_flow); ``lighting_model``: None (lighting not
      classified: colour always usable), ``"default"`` (the shipped model)
      or a model file; ``flow_min_speed`` (m/s), ``flow_min_distance`` (m),
      ``flow_min_angle_deg``: the flow usability rule.
    - ``accel_std``: CWNA acceleration noise in x and y, m/s²; ``smoothing``:
      exponential smoothing factor of the output, 1 = none.
    - ``fg_*``, ``n_median_frames``: the foreground test
      (``common.background.ForegroundParams``).
    """

    name = "reference"

    def __init__(
        self,
        particles: int = 1000,
        seed: int = 0,
        box_width_m: float = 0.45,
        box_depth_m: float = 0.45,
        box_height_m: float = 1.75,
        cell_m: float = 0.1,
        margin_m: float = 0.6,
        min_in_view: float = 0.5,
        occupancy_threshold: float = 0.25,
        min_cameras: int = 2,
        min_separation_m: float = 0.5,
        detect_box_m: float = 0.3,
        explain_scale: float = 1.6,
        min_free: float = 0.4,
        gate_m: float = 0.6,
        n_init: int = 3,
        max_misses: int = 10,
        flow: str = "dis",
        flow_scale: float = 0.5,
        histogram_bins: tuple[int, int] = (10, 10),
        histogram_parts: int = 2,
        histogram_scale: float = 0.25,
        foreground_cues: bool = True,
        appearance_rate: float = 0.05,
        min_visible: float = 0.9,
        occlusion: str = "hull",
        colour_lambda: float = 0.1,
        flow_lambda: float = 0.04,
        likelihood_form: str = "gaussian",
        fusion: str = "product",
        w_colour: float = 0.8,
        w_flow: float = 0.2,
        fusion_rules: bool = True,
        fusion_weights: tuple[tuple[float, float], ...] = (
            (0.8, 0.2),
            (1.0, 0.0),
            (0.3, 0.7),
            (1.0, 0.0),
        ),
        lighting_model: str | None = None,
        flow_min_speed: float = 0.2,
        flow_min_distance: float = 0.8,
        flow_min_angle_deg: float = 30.0,
        accel_std: float = 5.0,
        smoothing: float = 1.0,
        fg_min_difference: float = 24.0,
        fg_chroma: float = 0.12,
        fg_dark_ratio: float = 0.55,
        fg_bright_ratio: float = 1.6,
        fg_blur_px: int = 5,
        fg_open_px: int = 3,
        fg_close_px: int = 7,
        n_median_frames: int = 25,
    ) -> None:
        self.particles = particles
        self.seed = seed
        self.box_width_m = box_width_m
        self.box_depth_m = box_depth_m
        self.box_height_m = box_height_m
        self.cell_m = cell_m
        self.margin_m = margin_m
        self.min_in_view = min_in_view
        self.occupancy_threshold = occupancy_threshold
        self.min_cameras = min_cameras
        self.min_separation_m = min_separation_m
        self.detect_box_m = detect_box_m
        self.explain_scale = explain_scale
        self.min_free = min_free
        self.gate_m = gate_m
        self.n_init = n_init
        self.max_misses = max_misses
        self.flow = flow
        self.flow_scale = flow_scale
        self.histogram_bins = histogram_bins
        self.histogram_parts = histogram_parts
        self.histogram_scale = histogram_scale
        self.foreground_cues = foreground_cues
        self.appearance_rate = appearance_rate
        self.min_visible = min_visible
        self.occlusion = occlusion
        self.colour_lambda = colour_lambda
        self.flow_lambda = flow_lambda
        self.likelihood_form = likelihood_form
        self.fusion = fusion
        self.w_colour = w_colour
        self.w_flow = w_flow
        self.fusion_rules = fusion_rules
        self.fusion_weights = fusion_weights
        self.lighting_model = lighting_model
        self.flow_min_speed = flow_min_speed
        self.flow_min_distance = flow_min_distance
        self.flow_min_angle_deg = flow_min_angle_deg
        self.accel_std = accel_std
        self.smoothing = smoothing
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
        where = "reference tracker"
        if self.occlusion not in _OCCLUSION:
            raise UserInputError(
                f"{where}: occlusion must be one of {', '.join(_OCCLUSION)}, got {self.occlusion!r}"
            )
        for name in ("n_init", "max_misses", "min_cameras"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UserInputError(f"{where}: {name} must be an int >= 1, got {value!r}")
        for name in ("box_width_m", "box_depth_m", "box_height_m", "gate_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise UserInputError(f"{where}: {name} must be a positive number, got {value!r}")
        if not 0.0 <= self.min_visible <= 1.0:
            raise UserInputError(
                f"{where}: min_visible must be in [0, 1], got {self.min_visible!r}"
            )
        rules = np.asarray(self.fusion_weights, dtype=np.float64)
        if rules.shape != (4, 2) or np.any(rules < 0) or np.any(rules.sum(axis=1) <= 0):
            raise UserInputError(
                f"{where}: fusion_weights must be 4 pairs (w_colour, w_flow) >= 0, not both 0, "
                f"got {self.fusion_weights!r}"
            )

    def _flow_used(self) -> bool:
        """Whether a reachable fusion weight of the flow cue is positive (else flow is skipped)."""
        if not self.fusion_rules:
            return self.w_flow > 0
        reachable = (
            (0, 1, 2, 3) if self.lighting_model is not None else (0, 1)
        )  # colour bad needs it
        return any(self.fusion_weights[r][1] > 0 for r in reachable)

    def reset(self, scene: SceneInfo) -> None:
        from mhbench.trackers.common import (
            BackgroundModel,
            BoxModel,
            FloorGrid,
            ForegroundParams,
            project_grid,
        )

        from . import appearance, likelihood, occlusion, particle_filter, preprocess

        self._check_params()
        if not scene.tracking_area:
            raise UserInputError(
                "reference tracker: the scene has no tracking_area polygon (scenario.yaml "
                "tracking_area.polygon); the detection scan needs one"
            )
        if not scene.cameras:
            raise UserInputError("reference tracker: the scene has no cameras")
        cams = tuple(scene.cameras)
        self.cameras_ = cams
        self.camera_names_ = tuple(c.name for c in cams)
        self.dt_ = 1.0 / scene.fps
        self.rng_ = np.random.default_rng(self.seed)
        self.size_ = np.array([self.box_width_m, self.box_depth_m, self.box_height_m])
        # detection (§3.1.2), shared with the occupancy-kalman baseline
        box = BoxModel(self.detect_box_m, self.detect_box_m, self.box_height_m)
        wide = BoxModel(
            self.detect_box_m * self.explain_scale,
            self.detect_box_m * self.explain_scale,
            self.box_height_m,
        )
        self.grid_ = FloorGrid.over(scene.tracking_area, self.cell_m, self.margin_m)
        self.projection_ = project_grid(self.grid_, box, cams, self.min_in_view)
        self.explained_ = project_grid(self.grid_, wide, cams, 0.0)
        fg = ForegroundParams(
            min_difference=self.fg_min_difference,
            chroma=self.fg_chroma,
            dark_ratio=self.fg_dark_ratio,
            bright_ratio=self.fg_bright_ratio,
            blur_px=self.fg_blur_px,
            open_px=self.fg_open_px,
            close_px=self.fg_close_px,
        )
        self.backgrounds_ = [
            BackgroundModel(
                scene.backgrounds.get(n), n_median_frames=self.n_median_frames, params=fg
            )
            for n in self.camera_names_
        ]
        # the paper's modules
        self.pre_ = preprocess.Preprocessor(
            len(cams),
            preprocess.FlowConfig(
                method=self.flow if self._flow_used() else "none", scale=self.flow_scale
            ),
            hsv=False,  # HSV on the histogram grid only (BinnedImage.from_bgr)
        )
        h_bins, s_bins = self.histogram_bins
        self.hist_ = appearance.HistogramConfig(
            h_bins=h_bins, s_bins=s_bins, scale=self.histogram_scale, parts=self.histogram_parts
        )
        self.occlusion_ = occlusion.OcclusionConfig(
            region="hull" if self.occlusion == "off" else self.occlusion
        )
        self.likelihood_ = likelihood.LikelihoodConfig(
            colour_lambda=self.colour_lambda,
            flow_lambda=self.flow_lambda,
            form=self.likelihood_form,
            fusion=self.fusion,
            occlusion_weighting=self.occlusion != "off",
        )
        self.bank_ = particle_filter.ParticleBank(
            self.particles, particle_filter.CwnaMotion((self.accel_std, self.accel_std, 0.0))
        )
        self.smoother_ = particle_filter.ExponentialSmoother(self.smoothing)
        self.lighting_ = None
        if self.lighting_model is not None:
            from .lighting import LightingClassifier

            self.lighting_ = (
                LightingClassifier.default()
                if self.lighting_model == "default"
                else LightingClassifier.load(self.lighting_model)
            )
        n_cams, length = len(cams), self.hist_.length
        self.reference_ = np.zeros((0, n_cams, length))
        self.valid_ = np.zeros((0, n_cams), dtype=bool)
        self.misses_ = np.zeros(0, dtype=np.int64)
        self.score_ = np.zeros(0)
        self.candidates_ = np.zeros((0, 2))
        self.candidate_hits_ = np.zeros(0, dtype=np.int64)
        self.next_id_ = 0

    # ---- per frame

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        from mhbench.trackers.common import associate, detect_on_floor

        from .appearance import BinnedImage
        from .likelihood import CameraCues, MotionIntegral

        missing = [n for n in self.camera_names_ if n not in frame.images]
        if missing:
            raise UserInputError(
                f"reference tracker: frame {frame.index} has no image of camera(s) {missing}"
            )
        images = [frame.images[n] for n in self.camera_names_]
        masks = [bg.apply(img) for bg, img in zip(self.backgrounds_, images, strict=True)]
        views = self.pre_(images)
        cue_masks = masks if self.foreground_cues else [None] * len(images)
        cues = [
            CameraCues(
                BinnedImage.from_bgr(img, self.hist_, m),
                None
                if v.motion is None
                else MotionIntegral(v.motion, m, scale=self.histogram_scale),
            )
            for img, v, m in zip(images, views, cue_masks, strict=True)
        ]
        estimate = self._track(images, cues)
        det = detect_on_floor(
            masks,
            self.projection_,
            self.grid_,
            self.occupancy_threshold,
            self.min_cameras,
            self.min_separation_m,
            self.explained_,
            min_free=self.min_free,
        )
        a = associate(estimate[:, :2], det.xy, self.gate_m)
        self.misses_ += 1
        self.misses_[a.matches[:, 0]] = 0
        self.score_[a.matches[:, 0]] = det.score[a.matches[:, 1]]
        drop = self.misses_ > self.max_misses
        if len(estimate) > 1:  # two filters on one person: the younger one goes
            gap = np.hypot(*(estimate[:, None, :2] - estimate[None, :, :2]).transpose(2, 0, 1))
            close = np.triu(gap < self.min_separation_m, k=1)
            drop |= close.any(axis=0)  # filters are in order of birth
        for k in sorted(np.flatnonzero(drop).tolist(), reverse=True):
            self._drop(k)
        estimate = self.bank_.estimate() if self.bank_.ids else np.zeros((0, 6))
        free = det.xy[a.unmatched_detections]
        if len(free) and len(estimate):  # not on top of a target that took another detection
            gap = np.hypot(*(free[:, None, :] - estimate[None, :, :2]).transpose(2, 0, 1))
            free = free[gap.min(axis=1) >= self.min_separation_m]
        self._births(free, cues)
        return self._report()

    def _track(self, images: list[np.ndarray], cues: list[Any]) -> np.ndarray:
        """Predict, weigh, estimate, resample every filter; update the references."""
        from .appearance import update_references
        from .likelihood import evaluate

        bank = self.bank_
        if not bank.ids:
            return np.zeros((0, 6))
        bank.predict(self.dt_, self.rng_)
        predicted = bank.estimate()
        occ = self._occlusion(predicted[:, :3])
        w_colour, w_flow = self._fusion_weights(images, predicted, occ)
        res = evaluate(
            self.cameras_,
            cues,
            bank.states,
            self.size_,
            self.reference_,
            self.valid_,
            occ,
            self.dt_,
            self.likelihood_,
            w_colour=w_colour,
            w_flow=w_flow,
        )
        bank.update(res.log_global)
        estimate = bank.estimate()
        bank.resample(self.rng_)
        # the occlusion test again at the estimates: taking the predictions' instead
        # (a few centimetres away) cost 0.015 in MOTA on paper-five-targets
        seen = self._occlusion(estimate[:, :3])
        observed = self._histograms(cues, seen.rects)
        self.reference_, self.valid_ = update_references(
            self.reference_,
            self.valid_,
            observed,
            self._visible(seen),
            rate=self.appearance_rate,
            min_visible=self.min_visible,
        )
        return estimate

    def _occlusion(self, centres: np.ndarray) -> Any:
        from .occlusion import occlusion_test

        return occlusion_test(self.cameras_, centres, self.size_, None, self.occlusion_)

    def _visible(self, occ: Any) -> np.ndarray:
        """(T, C) visible fraction, or 1 in every view in frame with the occlusion test off."""
        if self.occlusion == "off":
            return (occ.in_frame_fraction > 0.0).astype(np.float64)
        return occ.visible_fraction

    def _histograms(self, cues: list[Any], rects: np.ndarray) -> np.ndarray:
        """(T, C, L) appearance vectors of the targets' regions (T, C, 4)."""
        return np.stack([c.image.histograms(rects[:, m]) for m, c in enumerate(cues)], axis=1)

    def _fusion_weights(
        self, images: list[np.ndarray], states: np.ndarray, occ: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 9 weights (T,), (T,): the §4.4 rule bank, or the fixed weights."""
        T = len(states)
        if not self.fusion_rules:
            return np.full(T, float(self.w_colour)), np.full(T, float(self.w_flow))
        colour_ok = np.ones(T, dtype=bool)
        if self.lighting_ is not None:
            good = np.array([self.lighting_.predict(img)[0] == "good" for img in images])
            seen = occ.weight > 0.0
            n_seen = seen.sum(axis=1)
            colour_ok = (seen & good[None, :]).sum(axis=1) * 2 >= np.maximum(n_seen, 1)
        xy, v = states[:, :2], states[:, 3:5]
        speed = np.hypot(v[:, 0], v[:, 1])
        flow_ok = speed >= self.flow_min_speed
        if T > 1:
            heading = np.arctan2(v[:, 1], v[:, 0])
            near = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
            turn = np.abs(np.angle(np.exp(1j * (heading[:, None] - heading[None, :]))))
            alike = (near < self.flow_min_distance) & (turn < np.radians(self.flow_min_angle_deg))
            np.fill_diagonal(alike, False)
            flow_ok &= ~alike.any(axis=1)
        rules = np.asarray(self.fusion_weights, dtype=np.float64)
        rule = np.where(colour_ok, np.where(flow_ok, 0, 1), np.where(flow_ok, 2, 3))
        return rules[rule, 0], rules[rule, 1]

    def _births(self, free: np.ndarray, cues: list[Any]) -> None:
        """Candidates from unexplained detections; those seen ``n_init`` frames become targets."""
        from mhbench.trackers.common import associate

        from .appearance import update_references

        a = associate(self.candidates_, free, self.gate_m)
        t, d = a.matches[:, 0], a.matches[:, 1]
        hits = np.concatenate([self.candidate_hits_[t] + 1, np.ones(len(a.unmatched_detections))])
        xy = np.concatenate([free[d], free[a.unmatched_detections]])
        born = hits >= self.n_init
        self.candidates_, self.candidate_hits_ = xy[~born], hits[~born].astype(np.int64)
        z = self.box_height_m / 2.0
        for x, y in xy[born]:
            self.bank_.add(self.next_id_, (x, y, z), self.rng_)
            self.next_id_ += 1
            n_cams = len(self.cameras_)
            self.reference_ = np.concatenate(
                [self.reference_, np.zeros((1, n_cams, self.hist_.length))]
            )
            self.valid_ = np.concatenate([self.valid_, np.zeros((1, n_cams), dtype=bool)])
            self.misses_ = np.concatenate([self.misses_, np.zeros(1, dtype=np.int64)])
            self.score_ = np.concatenate([self.score_, np.zeros(1)])
        if born.any():  # first references, from the views the newcomers are seen in unoccluded
            seen = self._occlusion(self.bank_.estimate()[:, :3])
            observed = self._histograms(cues, seen.rects)
            fresh = np.zeros(len(self.bank_.ids), dtype=bool)
            fresh[-int(born.sum()) :] = True
            ref, valid = update_references(
                self.reference_,
                self.valid_,
                observed,
                np.where(fresh[:, None], self._visible(seen), 0.0),
                rate=self.appearance_rate,
                min_visible=self.min_visible,
            )
            self.reference_, self.valid_ = ref, valid

    def _drop(self, k: int) -> None:
        tid = self.bank_.ids[k]
        self.bank_.remove(tid, self.rng_)
        self.smoother_.forget([tid])
        self.reference_ = np.delete(self.reference_, k, axis=0)
        self.valid_ = np.delete(self.valid_, k, axis=0)
        self.misses_ = np.delete(self.misses_, k)
        self.score_ = np.delete(self.score_, k)

    def _report(self) -> list[TrackedTarget]:
        if not self.bank_.ids:
            return []
        ids = self.bank_.ids
        xyz = self.smoother_(ids, self.bank_.estimate()[:, :3])
        return [
            TrackedTarget(int(tid), float(p[0]), float(p[1]), float(p[2]), float(s))
            for tid, p, s in sorted(zip(ids, xyz, self.score_, strict=True), key=lambda r: r[0])
        ]
