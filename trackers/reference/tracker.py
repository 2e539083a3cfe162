"""``reference``: the paper's tracker (Fig. 1) assembled from its modules.

`ReferenceTracker.step` runs the stages of Fig. 1 for the C cameras, each a
named call:

1. pre-processing: the lighting classes and the foreground masks
   (`light_change`, §3.1.1, §4.1-4.3), optical flow (`preprocess`), and per
   camera the binned H-S image and the motion integral (`_cues`);
2. detection: the floor scan (§3.1.2, ``common.detection``), suspended while
   fewer than ``detection__min_cameras`` cameras have a background that fits
   the light;
3. the tracker: predict every filter (Eq. 4) and match it to the detections
   (`association`), the occlusion test at the predictions (Eq. 1-3), the
   fusion weights (§4.4, Eq. 17-18, `fusion`), the fused likelihoods and the
   estimate (Eq. 5-10), resampling;
4. appearance update: the reference histograms from the views each target
   is seen in unoccluded at its estimate (§3.1.3);
5. background update: Eq. 14-16 in every camera rebuilding (`light_change`);
6. track management: detections support their filters, lost targets restart
   at theirs (§4.4), unsupported and duplicate targets go, newcomers become
   candidates and targets (`births`), kept in the track table (`tracks`).

The parameters come in groups (`params`), named ``<group>__<field>`` on the
command line and in `get_params`; a *preset* field left at None takes the
value of ``preset`` (`presets`). docs/reference-tracker.md maps every step to
the paper and gives the measured figures with their commands.

After each step ``module_seconds_`` holds the seconds per module and
``frame_trace_`` the per-frame trace (lighting classes, rebuilding cameras,
whether the scan ran, per target the cue distances and likelihoods, `trace`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import fields
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from mhbench.errors import UserInputError
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker
from mhbench.trackers.common.background import ForegroundParams

from .association import (
    NO_MATCHES,
    associate_tracks,
    detection_log_likelihood,
    duplicates,
    redetect,
    support,
)
from .births import Births, newcomers
from .light_change import Foreground, LightChange, Regions
from .params import (
    GROUPS,
    AppearanceParams,
    BackgroundParams,
    BoxParams,
    CueParams,
    DetectionParams,
    FilterParams,
    FusionParams,
    LightingParams,
    LikelihoodParams,
    OcclusionParams,
    ReferenceConfig,
    TrackParams,
    VerifierParams,
    filled,
    resolve,
)
from .presets import DEFAULT_TRACKER_RULES

if TYPE_CHECKING:
    from .preprocess import PreprocessedView

__all__ = ["DEFAULT_TRACKER_RULES", "ReferenceTracker"]

# the groups' defaults (instances are frozen: one shared default is safe)
_BOX, _FILTER, _DETECTION, _TRACKS = BoxParams(), FilterParams(), DetectionParams(), TrackParams()
_CUES, _OCCLUSION, _LIKELIHOOD = CueParams(), OcclusionParams(), LikelihoodParams()
_FUSION, _APPEARANCE, _LIGHTING = FusionParams(), AppearanceParams(), LightingParams()
_BACKGROUND, _VERIFIER, _FG = BackgroundParams(), VerifierParams(), ForegroundParams()

# the flat parameters of before the groups, for the "now called" hint of unknown names
_SAME_NAME = {
    "detection": "cell_m margin_m min_in_view occupancy_threshold min_cameras min_separation_m "
    "explain_scale min_free legs_threshold legs_band_m",
    "tracks": "gate_m reacquire_mps detection_sigma_m duplicate_m max_misses n_init birth_scan "
    "keep_out",
    "cues": "flow flow_scale histogram_bins histogram_parts histogram_scale foreground_cues",
    "filter": "accel_std smoothing",
    "fusion": "w_colour w_flow lost_redetect flow_min_speed flow_min_distance flow_min_angle_deg",
    "background": "n_median_frames rebuild_margin_m rebuild_max_s rebuild_refresh relight "
    "max_foreground retake_appearance",
}
_RENAMED = {k: f"{g}__{k}" for g, names in _SAME_NAME.items() for k in names.split()} | {
    **{f"box_{k}": f"box__{k}" for k in ("width_m", "depth_m", "height_m")},
    **{f"fg_{k}": f"fg__{k}" for k in [f.name for f in fields(ForegroundParams)]},
    "detect_box_m": "detection__box_m",
    "occlusion": "occlusion__region",
    "colour_lambda": "likelihood__colour_lambda",
    "flow_lambda": "likelihood__flow_lambda",
    "likelihood_form": "likelihood__form",
    "fusion": "fusion__form",
    "rule_fusion": "fusion__rule_bank",
    "fusion_rules": "fusion__rules",
    "appearance_rate": "appearance__rate",
    "min_visible": "appearance__min_visible",
    "lighting_model": "lighting__model",
    "light_every": "lighting__every",
    "light_confirm": "lighting__confirm",
    "background_update": "background__update",
    "background_plates": "background__plates",
}


class _Clock:
    """Adds the seconds since the last tick to a module's entry of ``seconds``."""

    def __init__(self, seconds: dict[str, float]) -> None:
        self.seconds = seconds
        self.since = time.perf_counter()

    def restart(self) -> None:
        self.since = time.perf_counter()

    def tick(self, module: str) -> None:
        now = time.perf_counter()
        self.seconds[module] = self.seconds.get(module, 0.0) + now - self.since
        self.since = now


class ReferenceTracker(Tracker):
    """The paper's real-time 3D multiple-human tracker (Nair et al. 2012).

    ``preset``: ``"paper"`` or ``"extended"`` (`presets.PRESETS`), the value of
    every group field left at None; ``particles``: the global particle budget,
    shared evenly (§3); ``seed``: seed of every random choice. The groups, one
    per stage (`params`, docs/reference-tracker.md "Parameters"): ``box``
    (`BoxParams`), ``filter`` (`FilterParams`), ``detection``
    (`DetectionParams`), ``tracks`` (`TrackParams`), ``cues`` (`CueParams`),
    ``occlusion`` (`OcclusionParams`), ``likelihood`` (`LikelihoodParams`),
    ``fusion`` (`FusionParams`), ``appearance`` (`AppearanceParams`),
    ``lighting`` (`LightingParams`), ``background`` (`BackgroundParams`),
    ``verifier`` (`VerifierParams`, not in the paper) and ``fg``
    (`common.background.ForegroundParams`).

    ``ReferenceTracker.from_params(fg__chroma=0.1)`` builds one from nested keys.
    """

    name = "reference"
    renamed_params = _RENAMED

    def __init__(
        self,
        preset: str = "extended",
        particles: int = 1000,
        seed: int = 0,
        box: BoxParams = _BOX,
        filter: FilterParams = _FILTER,
        detection: DetectionParams = _DETECTION,
        tracks: TrackParams = _TRACKS,
        cues: CueParams = _CUES,
        occlusion: OcclusionParams = _OCCLUSION,
        likelihood: LikelihoodParams = _LIKELIHOOD,
        fusion: FusionParams = _FUSION,
        appearance: AppearanceParams = _APPEARANCE,
        lighting: LightingParams = _LIGHTING,
        background: BackgroundParams = _BACKGROUND,
        verifier: VerifierParams = _VERIFIER,
        fg: ForegroundParams = _FG,
    ) -> None:
        self.preset = preset
        self.particles = particles
        self.seed = seed
        self.box = box
        self.filter = filter
        self.detection = detection
        self.tracks = tracks
        self.cues = cues
        self.occlusion = occlusion
        self.likelihood = likelihood
        self.fusion = fusion
        self.appearance = appearance
        self.lighting = lighting
        self.background = background
        self.verifier = verifier
        self.fg = fg

    # ---- set-up

    def reset(self, scene: SceneInfo) -> None:
        from mhbench.trackers.common import BackgroundModel

        from . import particle_filter
        from .tracks import TrackTable

        cfg = self.config_ = resolve(self.preset, {g: getattr(self, g) for g in GROUPS})
        self.rules_ = cfg.fusion.rule_table()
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
        self.size_ = np.array([cfg.box.width_m, cfg.box.depth_m, cfg.box.height_m])
        self.scan_ = self._detection_scan(scene, cfg)
        self.keep_out_ = cfg.tracks.keep_out_zones()
        self.verifier_ = self._person_verifier(cfg.verifier)
        self.not_persons_ = np.zeros((0, 3))  # x, y, time last found not a person
        self.time_ = 0.0  # the current frame's time, seconds (set by step)
        self.rejections_ = Births(cfg.tracks.n_init, cfg.tracks.gate_m)  # not yet confirmed
        self._paper_modules(cfg)
        bank = particle_filter.ParticleBank(
            self.particles,
            particle_filter.CwnaMotion((cfg.filter.accel_std, cfg.filter.accel_std, 0.0)),
        )
        smoother = particle_filter.ExponentialSmoother(cfg.filter.smoothing)
        self.tracks_ = TrackTable(bank, smoother, len(cams), self.hist_.length)
        self.births_ = Births(cfg.tracks.n_init, cfg.tracks.gate_m)
        self.next_id_ = 0
        backgrounds = [
            BackgroundModel(
                scene.backgrounds.get(n),
                n_median_frames=cfg.background.n_median_frames,
                params=cfg.fg,
            )
            for n in self.camera_names_
        ]
        self.light_ = LightChange(
            backgrounds,
            self.camera_names_,
            scene.backgrounds,
            self._classifier(cfg.lighting),
            cfg.background,
            cfg.lighting,
            self.dt_,
        )
        self.module_seconds_: dict[str, float] = {}
        self.frame_trace_: dict[str, Any] | None = None
        self.target_trace_: list[dict[str, Any]] = []

    def _detection_scan(self, scene: SceneInfo, cfg: ReferenceConfig) -> Any:
        """The §3.1.2 scan over the tracking area, shared with the occupancy-kalman baseline."""
        from mhbench.trackers.common import BoxModel, DetectionScan, FloorGrid, project_grid

        d, height = cfg.detection, cfg.box.height_m
        cams = tuple(scene.cameras)
        box = BoxModel(d.box_m, d.box_m, height)
        wide = BoxModel(d.box_m * d.explain_scale, d.box_m * d.explain_scale, height)
        grid = FloorGrid.over(scene.tracking_area, d.cell_m, d.margin_m)
        legs = None
        legs_threshold = filled(d.legs_threshold, "detection__legs_threshold")
        if legs_threshold > 0:
            low, high = d.legs_band_m
            band = BoxModel(d.box_m, d.box_m, high - low, lift_m=low)
            legs = project_grid(grid, band, cams, d.min_in_view)
        return DetectionScan(
            project_grid(grid, box, cams, d.min_in_view),
            grid,
            d.occupancy_threshold,
            d.min_cameras,
            d.min_separation_m,
            project_grid(grid, wide, cams, 0.0),
            d.min_free,
            legs,
            legs_threshold if legs is not None else 0.0,
        )

    def _paper_modules(self, cfg: ReferenceConfig) -> None:
        """The configurations of pre-processing, histograms, occlusion test and likelihood."""
        from . import appearance, likelihood, occlusion, preprocess

        c = cfg.cues
        self.pre_ = preprocess.Preprocessor(
            len(self.cameras_),
            preprocess.FlowConfig(
                method=c.flow if self._flow_used(cfg) else "none", scale=c.flow_scale
            ),
            hsv=False,  # HSV on the histogram grid only (BinnedImage.from_bgr)
        )
        h_bins, s_bins = c.histogram_bins
        self.hist_ = appearance.HistogramConfig(
            h_bins=h_bins,
            s_bins=s_bins,
            scale=c.histogram_scale,
            parts=filled(c.histogram_parts, "cues__histogram_parts"),
        )
        region = cfg.occlusion.region
        self.occlusion_ = occlusion.OcclusionConfig(
            region="hull" if region == "off" else filled(region, "occlusion__region")
        )
        self.likelihood_ = likelihood.LikelihoodConfig(
            colour_lambda=cfg.likelihood.colour_lambda,
            flow_lambda=cfg.likelihood.flow_lambda,
            form=cfg.likelihood.form,
            fusion=filled(cfg.fusion.form, "fusion__form"),
            occlusion_weighting=region != "off",
        )

    def _flow_used(self, cfg: ReferenceConfig) -> bool:
        """Whether a reachable fusion weight of the flow cue is positive (else flow is skipped)."""
        if not cfg.fusion.rule_bank:
            return cfg.fusion.w_flow > 0
        colour = ("good", "bad") if cfg.lighting.model is not None else ("good",)
        return any(self.rules_.rules[f"{c}/{f}"][1] > 0 for c in colour for f in ("good", "bad"))

    @staticmethod
    def _person_verifier(params: VerifierParams) -> Any:
        """The person verifier of ``verifier__model`` (`verifier.PersonVerifier`), or None."""
        if not params.on:
            return None
        from .verifier import PersonVerifier

        if params.model == "default":
            return PersonVerifier.default()
        return PersonVerifier.load(str(params.model))

    @staticmethod
    def _classifier(lighting: LightingParams) -> Any:
        """The §4.1-4.2 lighting classifier of ``lighting__model``, or None."""
        if lighting.model is None:
            return None
        from .lighting import LightingClassifier

        if lighting.model == "default":
            return LightingClassifier.default()
        return LightingClassifier.load(lighting.model)

    # ---- per frame: Fig. 1

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        self.time_ = frame.time  # seconds, for the verifier's memory
        images = self._images(frame)
        regions = partial(self._target_regions, images)
        self.module_seconds_ = {}
        clock = _Clock(self.module_seconds_)
        # pre-processing
        fg = self._foreground(images, regions, clock)
        views = self.pre_(images)
        clock.tick("flow")
        masks = self._masks(fg, regions, clock)
        cues = self._cues(images, views, masks)
        clock.tick("cues")
        # detection
        det = self._detect(masks, fg.usable, clock)
        # tracker: occlusion test, likelihood, fusion, estimate; appearance update
        estimate, matches = self._tracker(cues, det, clock)
        self.frame_trace_ = {
            "light_classes": self.light_.light_classes,
            "rebuilding": [bool(b) for b in fg.rebuilding | fg.unfit],
            "scan": det is not None,
            "targets": self.target_trace_,
        }
        clock.restart()
        # background update
        if fg.rebuilding.any():
            self.light_.rebuild(images, regions)
            clock.tick("background_update")
        if det is not None:  # else the targets keep their support until the scan resumes
            self._manage_tracks(
                det, estimate, matches, masks, fg.usable, regions, cues, images, clock
            )
        return self._report()

    def _images(self, frame: MultiViewFrame) -> list[np.ndarray]:
        missing = [n for n in self.camera_names_ if n not in frame.images]
        if missing:
            raise UserInputError(
                f"reference tracker: frame {frame.index} has no image of camera(s) {missing}"
            )
        return [frame.images[n] for n in self.camera_names_]

    def _foreground(self, images: list[np.ndarray], regions: Regions, clock: _Clock) -> Foreground:
        """Lighting classes and background subtraction (§3.1.1, §4.1-4.3); a camera whose
        rebuild starts drops the targets' references in it (``retake_appearance``)."""
        started = self.light_.watch(images, regions)
        clock.tick("lighting")
        fg = self.light_.segment(images, regions)
        self._retake_appearance([*started, *fg.started])
        clock.tick("foreground")
        return fg

    def _retake_appearance(self, cameras: list[int]) -> None:
        """With ``background__retake_appearance``, forget every reference of ``cameras``
        (of the old light)."""
        if self.config_.background.retake_appearance:
            for c in cameras:
                self.tracks_.valid[:, c] = False

    def _masks(self, fg: Foreground, regions: Regions, clock: _Clock) -> list[np.ndarray]:
        """Every camera's (H, W) uint8 foreground: its mask, or the local mask of §4.3."""
        if not LightChange.needs_local_masks(fg):
            return [m for m in fg.masks if m is not None]
        masks = self.light_.local_masks(fg, regions)
        clock.tick("background_update")
        return masks

    def _cues(
        self,
        images: list[np.ndarray],
        views: Sequence[PreprocessedView],
        masks: list[np.ndarray],
    ) -> list[Any]:
        """Per camera the binned H-S image and the motion integral (§3, §3.1.1), over the
        foreground with ``cues__foreground_cues``."""
        from .appearance import BinnedImage
        from .likelihood import CameraCues, MotionIntegral

        c = self.config_.cues
        cue_masks = masks if c.foreground_cues else [None] * len(images)
        return [
            CameraCues(
                BinnedImage.from_bgr(img, self.hist_, m),
                None if v.motion is None else MotionIntegral(v.motion, m, scale=c.histogram_scale),
            )
            for img, v, m in zip(images, views, cue_masks, strict=True)
        ]

    def _detect(self, masks: list[np.ndarray], usable: np.ndarray, clock: _Clock) -> Any:
        """The floor scan (§3.1.2) over the ``usable`` (C,) cameras' masks, or None while
        fewer than ``detection__min_cameras`` are usable (§4.3)."""
        if usable.sum() < self.config_.detection.min_cameras:
            return None
        excluded = (
            None
            if usable.all()
            else [np.full_like(m, not u) for m, u in zip(masks, usable, strict=True)]
        )
        det = self.scan_(masks, self._with_not_persons(excluded))
        clock.tick("detection")
        return det

    def _tracker(self, cues: list[Any], det: Any, clock: _Clock) -> tuple[np.ndarray, np.ndarray]:
        """Predict and associate, occlusion test, fusion weights, likelihood and estimate,
        then the appearance update. Returns the estimates (T, 6) and the matches (k, 2) of
        filter index to detection index of ``det`` (`FloorDetections`, or None)."""
        if not len(self.tracks_):
            self.target_trace_ = []
            return np.zeros((0, 6)), NO_MATCHES
        predicted, matches = self._predict(det)
        occ = self._occlusion(predicted[:, :3])
        clock.tick("occlusion")
        weights = self._fusion_weights(predicted, occ)
        clock.tick("fusion")
        estimate = self._estimate(cues, occ, weights, matches, det)
        clock.tick("likelihood")
        # the occlusion test again, at the estimates (docs/reference-tracker.md, Paper to code)
        seen = self._occlusion(estimate[:, :3])
        clock.tick("occlusion")
        self.target_trace_ = self._trace_targets(cues, estimate, seen, weights)
        clock.tick("trace")
        self._update_appearance(cues, seen)
        clock.tick("appearance")
        return estimate, matches

    def _predict(self, det: Any) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 4 for every filter, then association (`association.associate_tracks`):
        the predictions (T, 6), after any restart, and the matches (k, 2)."""
        bank = self.tracks_.bank
        bank.predict(self.dt_, self.rng_)
        predicted = bank.estimate()
        matches, restarted = associate_tracks(
            self.tracks_,
            predicted,
            det,
            self.config_.tracks,
            self.dt_,
            self.config_.box.height_m,
            self.rng_,
        )
        return (bank.estimate() if restarted else predicted), matches

    def _occlusion(self, centres: np.ndarray) -> Any:
        """The occlusion test (Eq. 1-3) of the target boxes at ``centres`` (T, 3)."""
        from .occlusion import occlusion_test

        return occlusion_test(self.cameras_, centres, self.size_, None, self.occlusion_)

    def _fusion_weights(self, states: np.ndarray, occ: Any) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 9 weights (T,), (T,): the §4.4 rule bank (Eq. 17-18), or the fixed weights.

        Sets the track table's ``lost`` where the bank gives both cues weight 0.
        """
        from .fusion import GOOD, FlowUsability, colour_usability, flow_usability

        f, tracks = self.config_.fusion, self.tracks_
        T = len(states)
        if not f.rule_bank:
            tracks.lost = np.zeros(T, dtype=bool)
            return np.full(T, float(f.w_colour)), np.full(T, float(f.w_flow))
        classes = self.light_.light_classes
        if classes is None:  # no classifier: colour always usable
            colour = np.full(T, GOOD)
        else:
            colour = colour_usability(np.asarray(classes), occ.weight)
        thresholds = FlowUsability(
            v_st=f.flow_min_speed,
            d_min=f.flow_min_distance,
            theta_min=float(np.radians(f.flow_min_angle_deg)),
        )
        flow = flow_usability(states[:, :2], states[:, 3:5], thresholds)
        tracks.lost = self.rules_.lost(colour, flow)
        w_colour, w_flow = self.rules_.weights(colour, flow)
        if not f.lost_redetect:  # a lost target keeps the colour cue instead
            w_colour = np.where(tracks.lost, 1.0, w_colour)
            tracks.lost[:] = False
        return w_colour, w_flow

    def _estimate(
        self,
        cues: list[Any],
        occ: Any,
        weights: tuple[np.ndarray, np.ndarray],
        matches: np.ndarray,
        det: Any,
    ) -> np.ndarray:
        """Weigh the particles by the fused likelihoods (Eq. 5-9) and the matched
        detections (``tracks__detection_sigma_m``), estimate (Eq. 10), resample; the
        estimates (T, 6)."""
        from .likelihood import evaluate

        bank, tracks = self.tracks_.bank, self.tracks_
        res = evaluate(
            self.cameras_,
            cues,
            bank.states,
            self.size_,
            tracks.reference,
            tracks.valid,
            occ,
            self.dt_,
            self.likelihood_,
            w_colour=weights[0],
            w_flow=weights[1],
        )
        sigma = filled(self.config_.tracks.detection_sigma_m, "tracks__detection_sigma_m")
        bank.update(res.log_global + detection_log_likelihood(bank.states, matches, det, sigma))
        estimate = bank.estimate()
        bank.resample(self.rng_)
        return estimate

    def _trace_targets(
        self,
        cues: list[Any],
        estimate: np.ndarray,
        seen: Any,
        weights: tuple[np.ndarray, np.ndarray],
    ) -> list[dict[str, Any]]:
        from .trace import target_rows

        f = self.config_.fusion
        return target_rows(
            self.cameras_,
            cues,
            self.tracks_,
            estimate,
            seen,
            self.size_,
            self.dt_,
            self.likelihood_,
            weights,
            (f.w_colour, f.w_flow),
        )

    def _update_appearance(
        self, cues: list[Any], seen: Any, only: np.ndarray | None = None
    ) -> None:
        """The reference histograms (§3.1.3) from the views each target is seen in
        unoccluded (``seen``: the occlusion test at the estimates); ``only`` (T,) bool
        restricts it to those targets."""
        from .appearance import update_references

        tracks, a = self.tracks_, self.config_.appearance
        visible = self._visible(seen)
        if only is not None:
            visible = np.where(only[:, None], visible, 0.0)
        tracks.reference, tracks.valid = update_references(
            tracks.reference,
            tracks.valid,
            self._histograms(cues, seen.rects),
            visible,
            rate=a.rate,
            min_visible=a.min_visible,
        )

    def _visible(self, occ: Any) -> np.ndarray:
        """(T, C) visible fraction, or 1 in every view in frame with the occlusion test off."""
        if self.config_.occlusion.region == "off":
            return (occ.in_frame_fraction > 0.0).astype(np.float64)
        return occ.visible_fraction

    def _histograms(self, cues: list[Any], rects: np.ndarray) -> np.ndarray:
        """(T, C, L) appearance vectors of the targets' regions (T, C, 4)."""
        return np.stack([c.image.histograms(rects[:, m]) for m, c in enumerate(cues)], axis=1)

    def _target_regions(
        self, images: list[np.ndarray], margin_m: float, ahead_s: float = 0.0
    ) -> list[np.ndarray]:
        """Per camera the (H, W) bool union of the targets' image regions (Eq. 11), of their
        boxes grown by ``margin_m`` on every side, at the filters' estimates moved on by
        their velocity for ``ahead_s`` seconds."""
        import cv2

        from .occlusion import occlusion_test

        if not len(self.tracks_):
            return [np.zeros(img.shape[:2], dtype=bool) for img in images]
        state = self.tracks_.bank.estimate()
        centres = state[:, :3] + ahead_s * state[:, 3:6]
        occ = occlusion_test(
            self.cameras_, centres, self.size_ + 2.0 * margin_m, None, self.occlusion_
        )
        return [
            cv2.resize(
                (lab >= 0).astype(np.uint8),
                (img.shape[1], img.shape[0]),
                interpolation=cv2.INTER_NEAREST,
            ).astype(bool)
            for lab, img in zip(occ.labels, images, strict=True)
        ]

    # ---- person verification (not in the paper: `verifier`)

    def _not_person_boxes(self) -> list[np.ndarray] | None:
        """Per camera the (H, W) bool union of the boxes of the points found not to be
        persons within ``verifier__memory_s`` (the scan's explaining box), or None."""
        recent = self.not_persons_[:, 2] > self.time_ - self.config_.verifier.memory_s
        if self.verifier_ is None or not recent.any():
            return None
        from .verifier import box_masks

        d = self.config_.detection
        size = d.box_m * d.explain_scale
        box = (size, size, self.config_.box.height_m)
        return box_masks(self.cameras_, self.not_persons_[recent, :2], box)

    def _with_not_persons(self, excluded: list[np.ndarray] | None) -> list[np.ndarray] | None:
        """``excluded`` (per camera (H, W), or None) with `_not_person_boxes` explained too."""
        boxes = self._not_person_boxes()
        if boxes is None:
            return excluded
        if excluded is None:
            return [b.astype(np.uint8) for b in boxes]
        return [(e != 0) | b for e, b in zip(excluded, boxes, strict=True)]

    def _verify_tracks(
        self, estimate: np.ndarray, masks: list[np.ndarray], images: list[np.ndarray]
    ) -> np.ndarray:
        """Each target's decision at its estimate, judged in the cameras where no other
        target's box overlaps its own (`verifier.usable_cameras`), into its running mean;
        (T,) bool, the targets judged not persons (``verifier__min_looks`` looks, mean
        <= threshold)."""
        tracks, v = self.tracks_, self.config_.verifier
        if self.verifier_ is None or not len(tracks):
            return np.zeros(len(tracks), dtype=bool)
        xy = estimate[:, :2]
        said = self.verifier_(self.cameras_, masks, images, xy, others=xy)
        alone = np.flatnonzero(np.isfinite(said))  # some camera could judge
        said = said[alone]
        first = tracks.looks[alone] == 0
        mean = (1 - v.track_rate) * tracks.person[alone] + v.track_rate * said
        tracks.person[alone] = np.where(first, said, mean)
        tracks.looks[alone] += 1
        return (tracks.looks >= v.min_looks) & (tracks.person <= v.threshold)

    def _verified(
        self, free: np.ndarray, masks: list[np.ndarray], images: list[np.ndarray]
    ) -> np.ndarray:
        """The newcomers ``free`` (k, 2) the verifier takes for persons. A point it rejects
        ``tracks__n_init`` frames in a row (followed as births are, `births.Births`) is
        remembered for ``verifier__memory_s``: its box is explained in both scans, so it
        neither makes detections nor ghosts with others (a person entering at the edge
        of the views is sometimes rejected once or twice, a machine every frame). A
        newcomer no camera can judge (each has another target's box over its own)
        waits: it is no candidate this frame."""
        v = self.config_.verifier
        keep = self.not_persons_[:, 2] > self.time_ - v.memory_s
        self.not_persons_ = self.not_persons_[keep]
        if self.verifier_ is None or not len(free):
            return free
        targets = self.tracks_.bank.estimate()[:, :2] if len(self.tracks_) else None
        said = self.verifier_(self.cameras_, masks, images, free, others=targets)
        if v.memory_s > 0:
            rejected = said <= v.threshold  # NaN (no camera could judge): not rejected
            confirmed = self.rejections_.update(free[rejected])
            found = np.column_stack([confirmed, np.full(len(confirmed), self.time_)])
            self.not_persons_ = np.concatenate([self.not_persons_, found])
        return free[said > v.threshold]

    # ---- track management

    def _manage_tracks(
        self,
        det: Any,
        estimate: np.ndarray,
        matches: np.ndarray,
        masks: list[np.ndarray],
        usable: np.ndarray,
        regions: Regions,
        cues: list[Any],
        images: list[np.ndarray],
        clock: _Clock,
    ) -> None:
        """Support, re-detection (§4.4), drops (``tracks__max_misses``, duplicates, targets
        the verifier finds not to be persons) and births (§3.1.2, of verified newcomers)
        after a frame of the scan ``det``; the verifier's time goes to ``verifier``."""
        cfg, tracks = self.config_, self.tracks_
        support(tracks, matches, det)
        if cfg.fusion.lost_redetect:
            redetect(tracks, matches, det.xy, cfg.box.height_m, self.rng_)
        drop = tracks.misses > cfg.tracks.max_misses
        drop |= duplicates(estimate, matches, cfg.tracks.duplicate_m)
        clock.tick("detection")
        drop |= self._verify_tracks(estimate, masks, images)
        clock.tick("verifier")
        for k in sorted(np.flatnonzero(drop).tolist(), reverse=True):
            tracks.remove(k, self.rng_)
        free = self._newcomers(np.delete(det.xy, matches[:, 1], axis=0), masks, usable, regions)
        clock.tick("detection")
        free = self._verified(free, masks, images)
        clock.tick("verifier")
        self._births(free, cues)
        clock.tick("detection")

    def _newcomers(
        self, free: np.ndarray, masks: list[np.ndarray], usable: np.ndarray, regions: Regions
    ) -> np.ndarray:
        """`births.newcomers` of the detections ``free`` (k, 2) no filter took."""
        estimate = self.tracks_.bank.estimate() if len(self.tracks_) else np.zeros((0, 6))
        boxes = self._not_person_boxes()
        if boxes is not None:  # the birth scan leaves them out too
            targets = regions

            def regions(margin_m: float, ahead_s: float = 0.0) -> list[np.ndarray]:
                taken = targets(margin_m, ahead_s)
                return [t | b for t, b in zip(taken, boxes, strict=True)]

        return newcomers(
            free,
            estimate,
            self.scan_,
            masks,
            usable,
            regions,
            self.config_.tracks,
            self.config_.detection.min_separation_m,
            self.keep_out_,
        )

    def _births(self, free: np.ndarray, cues: list[Any]) -> None:
        """Newcomers ``free`` (k, 2) to candidates; those seen ``tracks__n_init`` frames in
        a row become targets, with first references from their unoccluded views."""
        born = self.births_.update(free)
        z = self.config_.box.height_m / 2.0
        for x, y in born:
            self.tracks_.add(self.next_id_, (x, y, z), self.rng_)
            self.next_id_ += 1
        if len(born):
            seen = self._occlusion(self.tracks_.bank.estimate()[:, :3])
            fresh = np.zeros(len(self.tracks_), dtype=bool)
            fresh[-len(born) :] = True
            self._update_appearance(cues, seen, only=fresh)

    def _report(self) -> list[TrackedTarget]:
        tracks = self.tracks_
        if not len(tracks):
            return []
        xyz = tracks.smoother(tracks.ids, tracks.bank.estimate()[:, :3])
        return [
            TrackedTarget(int(tid), float(p[0]), float(p[1]), float(p[2]), float(s))
            for tid, p, s in sorted(
                zip(tracks.ids, xyz, tracks.score, strict=True), key=lambda r: r[0]
            )
        ]
