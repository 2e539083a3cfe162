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
4. on-line detection (§3.1.2, ``common.detection``), run before step 3:
   detections matched to a target's prediction support it (and, with
   ``detection_sigma_m``, weigh its particles); a target without support for
   ``max_misses`` frames is dropped, and so is one of two targets closer than
   ``duplicate_m`` (the one without a detection, else the younger); what a
   second scan with the tracked targets explained still finds becomes a
   candidate (``birth_scan``), and a candidate seen ``n_init`` frames in a row
   becomes a new target, with reference histograms from its unoccluded views.

The modality weights of Eq. 9 come from the rule bank of §4.4 (`fusion`) when
``rule_fusion`` is on: the colour cue is usable where the lighting
classifier (§4.1-4.2, `lighting`, ``lighting_model``) says ``good`` in the
views holding most of the target's view weight; the flow cue is usable when
the target moves faster than ``flow_min_speed`` and no moving target within
``flow_min_distance`` heads the same way. ``fusion_rules`` overrides the
bank (`DEFAULT_TRACKER_RULES` when None). Both cues unusable declares the
target lost: its filter only predicts, and the next detection that supports
it restarts the filter there under the same id (``lost_redetect``). With
``rule_fusion`` off the weights are ``w_colour`` and ``w_flow``.

Light changes (§4.3, `background_update`): each camera's lighting class feeds
a `LightChangeDetector`; on a change (or when a camera's mask is mostly
foreground: a change inside one class), that camera's background is rebuilt
by a `BackgroundRebuilder` from the pixels the targets expose while the
targets' grown regions serve as its foreground, and installed with
``BackgroundModel.set_background``; the detection scan leaves the camera out
and stops while fewer than ``min_cameras`` fit. ``background_update`` off
keeps the old reference. docs/reference-tracker.md maps every step to the
paper and gives the measured ablations per scenario.

Two configurations (`presets`): ``preset="paper"`` is only what the paper
describes, ``preset="extended"`` (the default) adds what helped on the
``dev`` suite; a parameter left at None takes its preset's value, one given
explicitly wins. docs/reference-tracker.md lists both, the readings where the
paper is silent, and the measured figures with their commands.

After each step ``module_seconds_`` holds the seconds per module and
``frame_trace_`` the per-frame trace (lighting classes, rebuilding cameras,
whether the scan ran, per target the cue distances and likelihoods) that the
harness stores and the report's paper figures draw.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np

from mhbench.errors import UserInputError
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker
from mhbench.trackers.common.background import ForegroundParams

from .presets import DEFAULT_TRACKER_RULES, PRESET_KEYS, resolve_preset

__all__ = ["DEFAULT_TRACKER_RULES", "ReferenceTracker"]

_FG = ForegroundParams()  # the fg_* parameters' defaults

_OCCLUSION = ("hull", "obb", "aabb", "off")
_PLATES = ("initial", "all")


class ReferenceTracker(Tracker):
    """The paper's real-time 3D multiple-human tracker (Nair et al. 2012).

    Parameters (metres, seconds, pixels). Those marked *preset* default to None:
    the value of ``preset`` (``"paper"`` or ``"extended"``, `presets.PRESETS`).

    - ``preset``: the configuration the *preset* parameters come from.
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
      support after which a target is dropped. ``reacquire_mps``: a filter
      that went n frames with detection suspended (§4.3) since its last
      matched detection is matched within ``gate_m + reacquire_mps * n / fps``,
      and one matched farther than ``gate_m`` restarts around its detection
      under the same id; 0 keeps the gate fixed. *preset*; not in the paper: after a
      light change every camera rebuilds its background at once, the scan
      is off for up to a second or two and filters on colour and flow alone
      drift from their person. Frames in which the scan runs but misses the
      filter do not widen the gate (two people merged into one detection
      would pull the other filter onto it).
    - ``detection_sigma_m``: a filter's matched detection (matched to its
      prediction within ``gate_m``) weighs its particles by a floor Gaussian
      of this std, next to the colour and flow cues; 0 is the paper's filter
      (detections only support targets). *preset*; not in the paper.
      ``duplicate_m``: two filters closer than this are one person (see
      `_duplicates`). ``birth_scan``: newcomers come from a second scan with
      the tracked targets' regions explained (§3.1.2 "cells taken by
      existing targets"), which keeps ghosts from being born.
      ``legs_threshold``, ``legs_band_m``: a camera counts for a floor cell in
      the scan only while the slice ``legs_band_m`` of its box (0.45-0.9 m:
      thighs, above a desk) is also this much foreground, or not in view; 0 is
      off. *preset*; not in the paper: foreground hanging in the air (a robot arm's
      links) fills the boxes of the cells its lines of sight cross in their
      upper part only (`common.detection.detect_on_floor`). ``keep_out``:
      floor polygons ``[[[x, y], ...], ...]`` (metres) where no target is
      born (a machine's cell); a target born outside may walk in.
    - ``flow``: ``dis``, ``farneback`` or ``none``; ``flow_scale``: its
      resolution (`preprocess.FlowConfig`).
    - ``histogram_bins``: (hue, saturation) bins; ``histogram_parts``: bands
      per region (*preset*, 1 in the paper); ``histogram_scale``: grid of the histograms and motion
      integrals; ``foreground_cues``: histograms and flow means over
      foreground pixels (background in one extra bin).
    - ``appearance_rate``: reference update rate; ``min_visible``: visible
      fraction a view needs to update a reference or give the first one.
    - ``occlusion``: region of the occlusion test (``hull``, ``obb``,
      ``aabb``) or ``off`` (*preset*, ``obb`` in the paper, Eq. 3).
    - ``colour_lambda``, ``flow_lambda``, ``likelihood_form``, ``fusion``
      (*preset*, ``sum`` in the paper): `likelihood.LikelihoodConfig`; ``w_colour``, ``w_flow``: fixed Eq. 9
      weights when ``rule_fusion`` is off.
    - ``rule_fusion``: the §4.4 rule bank on; ``fusion_rules``: the bank,
      ``{"good/good": [w_colour, w_flow], "good/bad": ..., "bad/good": ...,
      "bad/bad": ...}`` (*preset*: Fig. 8's `fusion.DEFAULT_RULES` in the paper,
      `presets.DEFAULT_TRACKER_RULES` extended); ``lost_redetect``:
      a target with both cues bad restarts at its next detection (else it
      keeps the colour cue); ``lighting_model``: None (lighting not
      classified: colour always usable), ``"default"`` (the shipped model)
      or a model file; ``flow_min_speed`` (m/s), ``flow_min_distance`` (m),
      ``flow_min_angle_deg``: the flow usability rule.
    - ``background_update``: rebuild a camera's background on a light change
      (§4.3); ``retake_appearance``: a camera's rebuild also drops every
      target's reference histogram in that camera (*preset*), retaken from the next
      unoccluded view (the old one describes the target under the old light;
      not in the paper, which keeps updating it at ``appearance_rate``);
      ``background_plates``: ``"initial"`` (only the plate of the
      first frame's light, the paper's setting) or ``"all"`` (the nearest
      plate each frame); ``light_every``: frames between classifications;
      ``light_confirm``: frames a new class must last; ``rebuild_margin_m``:
      growth of the target boxes for the regions and local masks;
      ``rebuild_max_s``: longest rebuild; ``rebuild_refresh``: retake every
      free pixel each frame of a rebuild (`BackgroundRebuilder`; *preset*, not in
      the paper); ``relight``: keep out of a rebuild what differs from the
      previous empty background relit to the new light, and fill a timed-out
      rebuild from it (*preset*, not in the paper); ``max_foreground``:
      foreground share above which a camera's reference no longer fits the
      light and is rebuilt (*preset*; 1: off, the paper).
    - ``accel_std``: CWNA acceleration noise in x and y, m/s²; ``smoothing``:
      exponential smoothing factor of the output, 1 = none.
    - ``fg_*``, ``n_median_frames``: the foreground test
      (``common.background.ForegroundParams``).
    """

    name = "reference"

    def __init__(
        self,
        preset: str = "extended",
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
        detect_box_m: float = 0.25,
        explain_scale: float = 1.6,
        min_free: float = 0.4,
        gate_m: float = 0.6,
        reacquire_mps: float | None = None,
        detection_sigma_m: float | None = None,
        duplicate_m: float = 0.3,
        birth_scan: bool = True,
        keep_out: Sequence[Sequence[Sequence[float]]] = (),
        legs_threshold: float | None = None,
        legs_band_m: tuple[float, float] = (0.45, 0.9),
        n_init: int = 3,
        max_misses: int = 10,
        flow: str = "dis",
        flow_scale: float = 0.5,
        histogram_bins: tuple[int, int] = (10, 10),
        histogram_parts: int | None = None,
        histogram_scale: float = 0.25,
        foreground_cues: bool = True,
        appearance_rate: float = 0.05,
        min_visible: float = 0.9,
        occlusion: str | None = None,
        colour_lambda: float = 0.1,
        flow_lambda: float = 0.04,
        likelihood_form: str = "gaussian",
        fusion: str | None = None,
        w_colour: float = 0.8,
        w_flow: float = 0.2,
        rule_fusion: bool = True,
        fusion_rules: Mapping[str, Sequence[float]] | None = None,
        lost_redetect: bool = True,
        retake_appearance: bool | None = None,
        lighting_model: str | None = "default",
        flow_min_speed: float = 0.2,
        flow_min_distance: float = 0.8,
        flow_min_angle_deg: float = 30.0,
        background_update: bool = True,
        background_plates: str = "initial",
        light_every: int = 1,
        light_confirm: int = 2,
        rebuild_margin_m: float = 0.15,
        rebuild_max_s: float = 1.0,
        rebuild_refresh: bool | None = None,
        relight: bool | None = None,
        max_foreground: float | None = None,
        accel_std: float = 5.0,
        smoothing: float = 1.0,
        fg_min_difference: float = _FG.min_difference,
        fg_chroma: float = _FG.chroma,
        fg_dark_ratio: float = _FG.dark_ratio,
        fg_bright_ratio: float = _FG.bright_ratio,
        fg_blur_px: int = _FG.blur_px,
        fg_open_px: int = _FG.open_px,
        fg_close_px: int = _FG.close_px,
        n_median_frames: int = 25,
    ) -> None:
        self.preset = preset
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
        self.reacquire_mps = reacquire_mps
        self.detection_sigma_m = detection_sigma_m
        self.duplicate_m = duplicate_m
        self.birth_scan = birth_scan
        self.keep_out = keep_out
        self.legs_threshold = legs_threshold
        self.legs_band_m = legs_band_m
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
        self.rule_fusion = rule_fusion
        self.fusion_rules = fusion_rules
        self.lost_redetect = lost_redetect
        self.retake_appearance = retake_appearance
        self.lighting_model = lighting_model
        self.flow_min_speed = flow_min_speed
        self.flow_min_distance = flow_min_distance
        self.flow_min_angle_deg = flow_min_angle_deg
        self.background_update = background_update
        self.background_plates = background_plates
        self.light_every = light_every
        self.light_confirm = light_confirm
        self.rebuild_margin_m = rebuild_margin_m
        self.rebuild_max_s = rebuild_max_s
        self.rebuild_refresh = rebuild_refresh
        self.relight = relight
        self.max_foreground = max_foreground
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
        if self.p_.occlusion not in _OCCLUSION:
            hint = " (the string 'off', not False)" if isinstance(self.p_.occlusion, bool) else ""
            raise UserInputError(
                f"{where}: occlusion must be one of {', '.join(_OCCLUSION)}, "
                f"got {self.p_.occlusion!r}{hint}"
            )
        for name in ("n_init", "max_misses", "min_cameras"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UserInputError(f"{where}: {name} must be an int >= 1, got {value!r}")
        for name in ("box_width_m", "box_depth_m", "box_height_m", "gate_m", "duplicate_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise UserInputError(f"{where}: {name} must be a positive number, got {value!r}")
        for name in ("detection_sigma_m", "reacquire_mps"):
            value = getattr(self.p_, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise UserInputError(
                    f"{where}: {name} must be a number >= 0 (0: off), got {value!r}"
                )
        legs = self.p_.legs_threshold
        if isinstance(legs, bool) or not (isinstance(legs, int | float) and 0.0 <= legs <= 1.0):
            raise UserInputError(
                f"{where}: legs_threshold must be in [0, 1] (0: off), got {self.p_.legs_threshold!r}"
            )
        band = self.legs_band_m
        if not (
            isinstance(band, Sequence)
            and len(band) == 2
            and all(isinstance(v, int | float) for v in band)
            and 0.0 <= band[0] < band[1] <= self.box_height_m
        ):
            raise UserInputError(
                f"{where}: legs_band_m must be [low, high] metres with 0 <= low < high <= "
                f"box_height_m ({self.box_height_m}), got {band!r}"
            )
        if not 0.0 <= self.min_visible <= 1.0:
            raise UserInputError(
                f"{where}: min_visible must be in [0, 1], got {self.min_visible!r}"
            )
        if self.background_plates not in _PLATES:
            raise UserInputError(
                f"{where}: background_plates must be one of {', '.join(_PLATES)}, "
                f"got {self.background_plates!r}"
            )
        for name in ("light_every", "light_confirm"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UserInputError(f"{where}: {name} must be an int >= 1, got {value!r}")
        if not 0.0 < self.p_.max_foreground <= 1.0:
            raise UserInputError(
                f"{where}: max_foreground must be in (0, 1], got {self.p_.max_foreground!r}"
            )
        for name in ("rebuild_margin_m", "rebuild_max_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise UserInputError(f"{where}: {name} must be a number >= 0, got {value!r}")

    def _keep_out_zones(self) -> list[Any]:
        """``keep_out`` as `TrackingArea` polygons; a bad one is refused with its index."""
        from pydantic import ValidationError

        from mhbench.scenario.room import TrackingArea

        if isinstance(self.keep_out, str | bytes) or not isinstance(self.keep_out, Sequence):
            raise UserInputError(
                f"reference tracker: keep_out must be a list of floor polygons "
                f"[[x, y], ...] in metres, got {self.keep_out!r}"
            )
        zones = []
        for i, polygon in enumerate(self.keep_out):
            try:
                zones.append(TrackingArea(polygon=polygon))
            except ValidationError as exc:
                raise UserInputError(
                    f"reference tracker: keep_out[{i}]: expected a polygon of >= 3 (x, y) "
                    f"vertices in metres, got {polygon!r} ({exc.errors()[0]['msg']})"
                ) from None
        return zones

    def _rules(self) -> Any:
        """The §4.4 rule bank: ``fusion_rules`` or `DEFAULT_TRACKER_RULES`, validated."""
        from .fusion import FusionRules

        rules = self.p_.fusion_rules
        if not isinstance(rules, Mapping):
            raise UserInputError(
                "reference tracker: fusion_rules must be a mapping like "
                '{"good/good": [0.8, 0.2], "good/bad": [1, 0], "bad/good": [0.3, 0.7], '
                f'"bad/bad": [0, 0]}} or None, got {rules!r}'
            )
        try:
            return FusionRules(dict(rules))
        except UserInputError as e:
            raise UserInputError(f"reference tracker: parameter fusion_rules: {e}") from None

    def _flow_used(self) -> bool:
        """Whether a reachable fusion weight of the flow cue is positive (else flow is skipped)."""
        if not self.rule_fusion:
            return self.w_flow > 0
        colour = ("good", "bad") if self.lighting_model is not None else ("good",)
        return any(self.rules_.rules[f"{c}/{f}"][1] > 0 for c in colour for f in ("good", "bad"))

    def reset(self, scene: SceneInfo) -> None:
        from mhbench.trackers.common import (
            BackgroundModel,
            BoxModel,
            DetectionScan,
            FloorGrid,
            project_grid,
        )

        from . import appearance, likelihood, occlusion, particle_filter, preprocess

        given = {k: getattr(self, k) for k in PRESET_KEYS}
        self.p_ = SimpleNamespace(**resolve_preset(self.preset, given))
        self._check_params()
        self.rules_ = self._rules()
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
        legs = None
        if self.p_.legs_threshold > 0:
            low, high = self.legs_band_m
            band = BoxModel(self.detect_box_m, self.detect_box_m, high - low, lift_m=low)
            legs = project_grid(self.grid_, band, cams, self.min_in_view)
        self.scan_ = DetectionScan(
            self.projection_,
            self.grid_,
            self.occupancy_threshold,
            self.min_cameras,
            self.min_separation_m,
            self.explained_,
            self.min_free,
            legs,
            self.p_.legs_threshold if legs is not None else 0.0,
        )
        self.keep_out_ = self._keep_out_zones()
        fg = ForegroundParams.from_attributes(self)
        self.plates_ = scene.backgrounds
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
            h_bins=h_bins, s_bins=s_bins, scale=self.histogram_scale, parts=self.p_.histogram_parts
        )
        self.occlusion_ = occlusion.OcclusionConfig(
            region="hull" if self.p_.occlusion == "off" else self.p_.occlusion
        )
        self.likelihood_ = likelihood.LikelihoodConfig(
            colour_lambda=self.colour_lambda,
            flow_lambda=self.flow_lambda,
            form=self.likelihood_form,
            fusion=self.p_.fusion,
            occlusion_weighting=self.p_.occlusion != "off",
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
        # frames with the scan suspended (§4.3) since the filter's last matched detection
        self.blind_ = np.zeros(0, dtype=np.int64)
        self.score_ = np.zeros(0)
        self.candidates_ = np.zeros((0, 2))
        self.candidate_hits_ = np.zeros(0, dtype=np.int64)
        self.next_id_ = 0
        # background update under light changes (§4.3): per camera, the last lighting
        # class, a change detector and a rebuilder; the plates are narrowed to the first
        # frame's at the first step when background_plates is "initial"
        from .background_update import BackgroundRebuilder, LightChangeDetector

        self.light_classes_: list[str] | None = None
        self.light_detector_ = LightChangeDetector(confirm=self.light_confirm)
        self.rebuilders_ = [BackgroundRebuilder(self.p_.rebuild_refresh) for _ in cams]
        self.rebuild_frames_ = np.zeros(len(cams), dtype=np.int64)
        self.known_background_: list[np.ndarray | None] = [None] * len(cams)
        self.relit_: list[np.ndarray | None] = [None] * len(cams)
        self.frames_seen_ = 0
        self.lost_ = np.zeros(0, dtype=bool)
        self.module_seconds_: dict[str, float] = {}
        self.frame_trace_: dict[str, Any] | None = None
        self.target_trace_: list[dict[str, Any]] = []

    # ---- per frame

    def _tick(self, module: str, since: float) -> float:
        """Add the time since ``since`` to ``module`` in ``module_seconds_``; returns now."""
        now = time.perf_counter()
        self.module_seconds_[module] = self.module_seconds_.get(module, 0.0) + now - since
        return now

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        from .appearance import BinnedImage
        from .likelihood import CameraCues, MotionIntegral

        missing = [n for n in self.camera_names_ if n not in frame.images]
        if missing:
            raise UserInputError(
                f"reference tracker: frame {frame.index} has no image of camera(s) {missing}"
            )
        self.module_seconds_ = {}
        t = time.perf_counter()
        images = [frame.images[n] for n in self.camera_names_]
        if self.frames_seen_ == 0 and self.background_plates == "initial":
            for name, bg, img in zip(self.camera_names_, self.backgrounds_, images, strict=True):
                state = bg.plate_state(img)  # the empty scene as the first frame is lit
                if state is not None:
                    bg.set_background(self.plates_[name][state])
                    self.known_background_[self.camera_names_.index(name)] = self.plates_[name][
                        state
                    ]
        self.frames_seen_ += 1
        self._watch_lighting(images)
        t = self._tick("lighting", t)
        rebuilding = np.array([r.active for r in self.rebuilders_])
        masks: list[np.ndarray | None] = [
            None if busy else bg.apply(img)
            for bg, img, busy in zip(self.backgrounds_, images, rebuilding, strict=True)
        ]
        # a camera whose mask is mostly foreground sees a light its reference does not
        # fit (a change the classifier missed, a flicker): with background_update on it
        # rebuilds like on a class change; either way it sits the detection scan out
        unfit = np.array([m is not None and m.mean() > self.p_.max_foreground for m in masks])
        if self.background_update and unfit.any():
            occupied = self._target_regions(images, self.rebuild_margin_m)
            for c in np.flatnonzero(unfit):
                self._start_rebuild(c, images[c], occupied[c])
                masks[c] = None
            rebuilding |= unfit
            unfit[:] = False
        t = self._tick("foreground", t)
        views = self.pre_(images)
        t = self._tick("flow", t)
        if rebuilding.any() or unfit.any():  # the local masks of §4.3 around the targets
            for c in np.flatnonzero(unfit):
                masks[c] = None
            full = self._local_masks(images, masks)
            t = self._tick("background_update", t)
        else:
            full = [m for m in masks if m is not None]
        cue_masks = full if self.foreground_cues else [None] * len(images)
        cues = [
            CameraCues(
                BinnedImage.from_bgr(img, self.hist_, m),
                None
                if v.motion is None
                else MotionIntegral(v.motion, m, scale=self.histogram_scale),
            )
            for img, v, m in zip(images, views, cue_masks, strict=True)
        ]
        t = self._tick("cues", t)
        usable = ~rebuilding & ~unfit
        det = None
        if usable.sum() >= self.min_cameras:
            det = self.scan_(
                full,
                None
                if usable.all()
                else [np.full_like(m, not u) for m, u in zip(full, usable, strict=True)],
            )
            t = self._tick("detection", t)
        estimate, matches = self._track(cues, det)
        self.frame_trace_ = {
            "light_classes": self.light_classes_,
            "rebuilding": [bool(b) for b in rebuilding | unfit],
            "scan": det is not None,
            "targets": self.target_trace_,
        }
        t = time.perf_counter()
        if rebuilding.any():
            self._rebuild(images)
            t = self._tick("background_update", t)
        if det is None:
            # detection suspended (§4.3): too few cameras with a background that fits the
            # light for the scan; the targets keep their support until it resumes
            return self._report()
        self.misses_ += 1
        self.misses_[matches[:, 0]] = 0
        self.score_[matches[:, 0]] = det.score[matches[:, 1]]
        self._redetect(matches, det.xy)
        drop = self.misses_ > self.max_misses
        drop |= self._duplicates(estimate, matches)
        for k in sorted(np.flatnonzero(drop).tolist(), reverse=True):
            self._drop(k)
        free = self._newcomers(np.delete(det.xy, matches[:, 1], axis=0), full, usable, images)
        self._births(free, cues)
        self._tick("detection", t)
        return self._report()

    def _newcomers(
        self,
        free: np.ndarray,
        masks: list[np.ndarray],
        usable: np.ndarray,
        images: list[np.ndarray],
    ) -> np.ndarray:
        """Floor points (k, 2) where someone no filter tracks may stand, from the
        detections (k', 2) no filter took, this frame's foreground ``masks`` and the
        (C,) bool cameras ``usable`` for the scan.

        With ``birth_scan`` the scan runs again with every tracked target's region
        explained from the start (§3.1.2: "cells taken by existing targets"): a
        newcomer is seen in ``min_cameras`` cameras outside them, a ghost where the
        lines of sight of tracked people cross is not; its points are left out
        closer than ``duplicate_m`` to a target (one track on two people walking
        side by side splits), the others closer than ``min_separation_m``.
        """
        estimate = self.bank_.estimate() if self.bank_.ids else np.zeros((0, 6))
        keep_off = self.min_separation_m
        if len(free) and len(estimate) and self.birth_scan:
            keep_off = self.duplicate_m  # seen outside every tracked region already
            taken = self._target_regions(images, 0.0)
            free = self.scan_(masks, [r | ~u for r, u in zip(taken, usable, strict=True)]).xy
        if len(free) and len(estimate):  # not on top of a target that took another detection
            gap = np.hypot(*(free[:, None, :] - estimate[None, :, :2]).transpose(2, 0, 1))
            free = free[gap.min(axis=1) >= keep_off]
        for zone in self.keep_out_:
            free = free[~zone.contains(free)]
        return free

    def _watch_lighting(self, images: list[np.ndarray]) -> None:
        """Classify each camera's lighting (every ``light_every`` frames, §4.1-4.2) and, with
        ``background_update`` on, start a camera's background rebuild on a change (§4.3)."""
        if self.lighting_ is None:
            return
        if self.light_classes_ is None or (self.frames_seen_ - 1) % self.light_every == 0:
            self.light_classes_ = [str(self.lighting_.predict(img)[0]) for img in images]
            changed = self.light_detector_.update(self.light_classes_)
            if self.background_update:
                occupied = self._target_regions(images, self.rebuild_margin_m)
                for c in np.flatnonzero(changed):
                    self._start_rebuild(c, images[c], occupied[c])

    def _target_regions(
        self, images: list[np.ndarray], margin_m: float, ahead_s: float = 0.0
    ) -> list[np.ndarray]:
        """Per camera the (H, W) bool union of the targets' image regions (Eq. 11), of their
        boxes grown by ``margin_m`` on every side, at the filters' estimates moved on by
        their velocity for ``ahead_s`` seconds."""
        import cv2

        from .occlusion import occlusion_test

        if not self.bank_.ids:
            return [np.zeros(img.shape[:2], dtype=bool) for img in images]
        state = self.bank_.estimate()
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

    def _local_masks(
        self, images: list[np.ndarray], masks: list[np.ndarray | None]
    ) -> list[np.ndarray]:
        """The foreground of the rebuilding cameras (None in ``masks``): the targets' regions
        at the predicted positions, grown by ``rebuild_margin_m`` (`background_update.local_mask`
        adds a pixel for the rasterisation at the occlusion test's scale)."""
        from .background_update import local_mask

        regions = self._target_regions(images, self.rebuild_margin_m, ahead_s=self.dt_)
        return [
            local_mask(r, 1).astype(np.uint8) if m is None else m
            for r, m in zip(regions, masks, strict=True)
        ]

    def _start_rebuild(self, c: int, image: np.ndarray, occupied: np.ndarray) -> None:
        """Eq. 12-13 in camera ``c``; ``occupied`` also takes what differs from the
        relit previous background (`_relit`): people no filter covers yet."""
        self.relit_[c] = self._relit(c, image, occupied) if self.p_.relight else None
        self.rebuilders_[c].start(image, occupied | self._unexplained(c, image))
        self.rebuild_frames_[c] = 0
        if self.p_.retake_appearance:  # the references in this camera are of the old light
            self.valid_[:, c] = False

    def _relit(self, c: int, image: np.ndarray, occupied: np.ndarray) -> np.ndarray | None:
        """The first known empty background of camera ``c`` (the initial plate, else the
        first rebuilt one; relighting a rebuilt image would carry its flaws on) under
        the new light: times a smooth
        per-channel gain field new / old measured outside ``occupied`` (normalised box
        filter an eighth of the image wide); None where no previous one is known."""
        import cv2

        old = self.known_background_[c]
        if old is None:
            return None
        free = (~occupied).astype(np.float32)
        ratio = (image.astype(np.float32) + 1.0) / (old.astype(np.float32) + 1.0)
        size = max(3, image.shape[1] // 8) | 1
        weight = cv2.boxFilter(free, -1, (size, size), normalize=False)
        field = cv2.boxFilter(ratio * free[..., None], -1, (size, size), normalize=False)
        gain = field / np.maximum(weight, 1e-6)[..., None]
        gain[weight < 1e-3] = np.median(ratio[free > 0], axis=0) if free.any() else 1.0
        return np.clip(old * gain, 0, 255).round().astype(np.uint8)

    def _unexplained(self, c: int, image: np.ndarray) -> np.ndarray:
        """(H, W) bool: foreground of ``image`` against the relit background of camera ``c``
        (nothing where there is none), grown by a few pixels."""
        from mhbench.trackers.common import foreground_mask

        from .background_update import local_mask

        relit = self.relit_[c]
        if relit is None:
            return np.zeros(image.shape[:2], dtype=bool)
        fg = foreground_mask(image, relit, self.backgrounds_[c].params).astype(bool)
        return local_mask(fg, max(1, image.shape[1] // 80))

    def _rebuild(self, images: list[np.ndarray]) -> None:
        """Eq. 14-16 in every rebuilding camera; a complete (or timed-out) reference image
        goes into the camera's background model and its detection resumes."""
        occupied = self._target_regions(images, self.rebuild_margin_m)
        limit = max(1, round(self.rebuild_max_s / self.dt_))
        for c, rebuilder in enumerate(self.rebuilders_):
            if not rebuilder.active:
                continue
            self.rebuild_frames_[c] += 1
            done = rebuilder.update(images[c], occupied[c] | self._unexplained(c, images[c]))
            if not done and self.rebuild_frames_[c] < limit:
                continue
            assert rebuilder.reference is not None and rebuilder.covered is not None
            reference, covered = rebuilder.reference, rebuilder.covered
            if not done:  # still occupied after rebuild_max_s: fill the rest (see _fill)
                reference[~covered] = self._fill(c, images[c], covered, occupied[c])
            self.backgrounds_[c].set_background(reference)
            if self.known_background_[c] is None:  # else keep the cleaner first plate
                self.known_background_[c] = reference.copy()
            rebuilder.covered[:] = True  # idle

    def _fill(
        self, c: int, image: np.ndarray, covered: np.ndarray, occupied: np.ndarray
    ) -> np.ndarray:
        """Pixels (n, 3) uint8 for the part of camera ``c``'s image a rebuild did not cover:
        inside the targets' regions ``occupied`` the relit previous background (the
        current image where none is known), elsewhere the current image (light the
        relit one does not explain, e.g. a steep gradient near a lamp)."""
        relit = self.relit_[c]
        out = image.copy()
        if relit is not None:
            out[occupied] = relit[occupied]
        return out[~covered]

    def _redetect(self, matches: np.ndarray, xy: np.ndarray) -> None:
        """Re-detection of lost targets (§4.4): a lost target's filter restarts around the
        detection it is matched to, keeping its id."""
        if not self.lost_redetect or not self.lost_.any():
            return
        for k, d in matches:
            if self.lost_[k]:
                self._restart(k, xy[d])

    def _associate(self, predicted: np.ndarray, det: Any) -> tuple[np.ndarray, bool]:
        """Matches (k, 2) of filter index to detection index, from the predictions (T, 6)
        and this frame's detections (None while the scan is suspended), and whether a
        filter restarted.

        A filter's gate is ``gate_m`` widened by ``reacquire_mps`` times the time
        the scan was suspended since its last match (``blind_``); one matched
        beyond ``gate_m`` drifted while the scan was off and restarts on its
        detection.
        """
        from mhbench.trackers.common import associate

        if det is None:
            self.blind_ += 1
            return np.zeros((0, 2), dtype=np.int64), False
        gate = self.gate_m + self.p_.reacquire_mps * self.dt_ * self.blind_
        matches = associate(predicted[:, :2], det.xy, gate).matches
        self.blind_[matches[:, 0]] = 0
        far = np.hypot(*(predicted[matches[:, 0], :2] - det.xy[matches[:, 1]]).T) > self.gate_m
        for k, d in matches[far]:
            self._restart(int(k), det.xy[d])
        return matches, bool(far.any())

    def _restart(self, k: int, xy: np.ndarray) -> None:
        """Filter ``k``'s particles anew around floor point ``xy`` (2,), at rest, equal weights."""
        n = self.bank_.states.shape[1]
        centre = np.array([xy[0], xy[1], self.box_height_m / 2.0, 0.0, 0.0, 0.0])
        std = np.array([0.1, 0.1, 0.0, 0.3, 0.3, 0.0])
        self.bank_.states[k] = centre + self.rng_.standard_normal((n, 6)) * std
        self.bank_.weights[k] = 1.0 / n

    def _track(self, cues: list[Any], det: Any) -> tuple[np.ndarray, np.ndarray]:
        """Predict, weigh, estimate, resample every filter; update the references.

        ``det``: this frame's `FloorDetections` (None while detection is suspended),
        matched to the predictions (`_associate`). Returns the estimates (T, 6)
        and the matches (k, 2) of filter index to detection index.
        """

        from .appearance import update_references
        from .likelihood import evaluate

        bank = self.bank_
        no_matches = np.zeros((0, 2), dtype=np.int64)
        if not bank.ids:
            self.target_trace_ = []
            return np.zeros((0, 6)), no_matches
        t = time.perf_counter()
        bank.predict(self.dt_, self.rng_)
        predicted = bank.estimate()
        matches, restarted = self._associate(predicted, det)
        if restarted:
            predicted = bank.estimate()
        occ = self._occlusion(predicted[:, :3])
        t = self._tick("occlusion", t)
        w_colour, w_flow = self._fusion_weights(predicted, occ)
        t = self._tick("fusion", t)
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
        bank.update(res.log_global + self._detection_log_likelihood(matches, det))
        estimate = bank.estimate()
        bank.resample(self.rng_)
        t = self._tick("likelihood", t)
        # the occlusion test again at the estimates: taking the predictions' instead
        # (a few centimetres away) cost 0.015 in MOTA on paper-five-targets
        seen = self._occlusion(estimate[:, :3])
        t = self._tick("occlusion", t)
        self.target_trace_ = self._trace_targets(cues, estimate, seen, w_colour, w_flow)
        t = self._tick("trace", t)
        observed = self._histograms(cues, seen.rects)
        self.reference_, self.valid_ = update_references(
            self.reference_,
            self.valid_,
            observed,
            self._visible(seen),
            rate=self.appearance_rate,
            min_visible=self.min_visible,
        )
        self._tick("appearance", t)
        return estimate, matches

    def _trace_targets(
        self,
        cues: list[Any],
        estimate: np.ndarray,
        seen: Any,
        w_colour: np.ndarray,
        w_flow: np.ndarray,
    ) -> list[dict[str, Any]]:
        """Per target at its estimate (T, 6), for ``frame_trace_``: the Eq. 5 and Eq. 7
        distances (means over the views, weighed like the likelihood), the Eq. 6 and
        Eq. 8 log-likelihoods, Eq. 9 with this frame's weights (``log_fused``) and with
        the fixed ``w_colour``, ``w_flow`` (``log_fixed``, "without fusion"); None for
        a cue that is not computed. ``seen``: the occlusion test at the estimates."""
        from .likelihood import evaluate, fuse, view_weights

        res = evaluate(
            self.cameras_,
            cues,
            estimate[:, None, :],
            self.size_,
            self.reference_,
            self.valid_,
            seen,
            self.dt_,
            self.likelihood_,
            w_colour=1.0,
            w_flow=1.0,
        )
        views = view_weights(seen, self.likelihood_.occlusion_weighting)

        def mean(d: np.ndarray | None, w: np.ndarray) -> list[float | None]:
            if d is None:
                return [None] * len(estimate)
            d, w = d[:, 0, :], np.where(np.isfinite(d[:, 0, :]), w, 0.0)
            total = w.sum(axis=1)
            value = np.where(w > 0, d, 0.0).sum(axis=1) / np.maximum(total, 1e-12)
            return [float(v) if n > 0 else None for v, n in zip(value, total, strict=True)]

        def column(a: np.ndarray | None) -> list[float | None]:
            return [None] * len(estimate) if a is None else [float(v) for v in a[:, 0]]

        lc, lf = res.log_colour, res.log_flow
        fused = fuse(lc, lf, w_colour, w_flow, self.likelihood_.fusion)
        fixed = fuse(lc, lf, float(self.w_colour), float(self.w_flow), self.likelihood_.fusion)
        rows = zip(
            self.bank_.ids,
            mean(res.colour_distance, views * self.valid_),
            mean(res.flow_distance, views),
            column(lc),
            column(lf),
            column(fused),
            column(fixed),
            w_colour,
            w_flow,
            self.lost_,
            strict=True,
        )
        keys = [
            "id",
            "colour_distance",
            "flow_distance",
            "log_colour",
            "log_flow",
            "log_fused",
            "log_fixed",
            "w_colour",
            "w_flow",
            "lost",
        ]
        return [
            dict(zip(keys, (int(i), *values, float(wc), float(wf), bool(lost)), strict=True))
            for i, *values, wc, wf, lost in rows
        ]

    def _detection_log_likelihood(self, matches: np.ndarray, det: Any) -> np.ndarray | float:
        """(T, n) log-likelihood of each particle given its filter's matched detection:
        an isotropic floor Gaussian of std ``detection_sigma_m`` around the detection
        (0 for unmatched filters; 0 everywhere with ``detection_sigma_m`` = 0)."""
        if not self.p_.detection_sigma_m or not len(matches):
            return 0.0
        states = self.bank_.states
        out = np.zeros(states.shape[:2])
        k, d = matches[:, 0], matches[:, 1]
        diff = states[k, :, :2] - det.xy[d][:, None, :]
        out[k] = -0.5 * (diff**2).sum(axis=2) / self.p_.detection_sigma_m**2
        return out

    def _duplicates(self, estimate: np.ndarray, matches: np.ndarray) -> np.ndarray:
        """(T,) bool, the filters to drop as duplicates: of two filters closer than
        ``duplicate_m`` on the floor, the one without a detection this frame, or
        the younger when neither has one (filters are in order of birth). Two filters
        on two detections are two people passing close, and both stay."""
        drop = np.zeros(len(estimate), dtype=bool)
        if len(estimate) < 2:
            return drop
        matched = np.zeros(len(estimate), dtype=bool)
        matched[matches[:, 0]] = True
        gap = np.hypot(*(estimate[:, None, :2] - estimate[None, :, :2]).transpose(2, 0, 1))
        for i, j in zip(*np.nonzero(np.triu(gap < self.duplicate_m, k=1)), strict=True):
            if drop[i] or drop[j]:
                continue
            if not (matched[i] and matched[j]):
                drop[i if matched[j] else j] = True
        return drop

    def _occlusion(self, centres: np.ndarray) -> Any:
        from .occlusion import occlusion_test

        return occlusion_test(self.cameras_, centres, self.size_, None, self.occlusion_)

    def _visible(self, occ: Any) -> np.ndarray:
        """(T, C) visible fraction, or 1 in every view in frame with the occlusion test off."""
        if self.p_.occlusion == "off":
            return (occ.in_frame_fraction > 0.0).astype(np.float64)
        return occ.visible_fraction

    def _histograms(self, cues: list[Any], rects: np.ndarray) -> np.ndarray:
        """(T, C, L) appearance vectors of the targets' regions (T, C, 4)."""
        return np.stack([c.image.histograms(rects[:, m]) for m, c in enumerate(cues)], axis=1)

    def _fusion_weights(self, states: np.ndarray, occ: Any) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 9 weights (T,), (T,): the §4.4 rule bank (Eq. 17-18), or the fixed weights.

        Sets ``lost_`` where the bank gives both cues weight 0 (the target is lost).
        """
        from .fusion import GOOD, FlowUsability, colour_usability, flow_usability

        T = len(states)
        if not self.rule_fusion:
            self.lost_ = np.zeros(T, dtype=bool)
            return np.full(T, float(self.w_colour)), np.full(T, float(self.w_flow))
        if self.light_classes_ is None:  # no classifier: colour always usable
            colour = np.full(T, GOOD)
        else:
            colour = colour_usability(np.asarray(self.light_classes_), occ.weight)
        thresholds = FlowUsability(
            v_st=self.flow_min_speed,
            d_min=self.flow_min_distance,
            theta_min=float(np.radians(self.flow_min_angle_deg)),
        )
        flow = flow_usability(states[:, :2], states[:, 3:5], thresholds)
        self.lost_ = self.rules_.lost(colour, flow)
        w_colour, w_flow = self.rules_.weights(colour, flow)
        if not self.lost_redetect:  # a lost target keeps the colour cue instead
            w_colour = np.where(self.lost_, 1.0, w_colour)
            self.lost_[:] = False
        return w_colour, w_flow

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
            self.blind_ = np.concatenate([self.blind_, np.zeros(1, dtype=np.int64)])
            self.score_ = np.concatenate([self.score_, np.zeros(1)])
            self.lost_ = np.concatenate([self.lost_, np.zeros(1, dtype=bool)])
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
        self.blind_ = np.delete(self.blind_, k)
        self.score_ = np.delete(self.score_, k)
        self.lost_ = np.delete(self.lost_, k)

    def _report(self) -> list[TrackedTarget]:
        if not self.bank_.ids:
            return []
        ids = self.bank_.ids
        xyz = self.smoother_(ids, self.bank_.estimate()[:, :3])
        return [
            TrackedTarget(int(tid), float(p[0]), float(p[1]), float(p[2]), float(s))
            for tid, p, s in sorted(zip(ids, xyz, self.score_, strict=True), key=lambda r: r[0])
        ]
