"""The reference tracker's parameters in typed groups, one a stage of the paper's Fig. 1.

Each group is a frozen dataclass that checks itself when built (a bad value
is refused in one line naming its key, ``tracks__n_init``, and what was
expected). `ReferenceTracker` takes one instance per group; on the command
line, in `ReferenceTracker.get_params` and in ``run.json`` a field is named
``<group>__<field>`` (scikit-learn's nested keys): ``--param fg__chroma=0.1``.

A field left at None is a *preset* field (`presets.PRESETS`): it takes the
value of the tracker's ``preset``; `resolve` returns the groups with every
such field filled and the checks across groups done.

Units: metres, seconds, pixels.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from mhbench.errors import UserInputError
from mhbench.trackers.common.background import ForegroundParams

if TYPE_CHECKING:
    from .likelihood import Form, Fusion
    from .occlusion import Region
    from .preprocess import FlowMethod

__all__ = [
    "GROUPS",
    "AppearanceParams",
    "BackgroundParams",
    "BoxParams",
    "CueParams",
    "DetectionParams",
    "FilterParams",
    "ForegroundParams",
    "FusionParams",
    "LightingParams",
    "LikelihoodParams",
    "OcclusionParams",
    "ReferenceConfig",
    "TrackParams",
    "VerifierParams",
    "filled",
    "resolve",
]

WHERE = "reference tracker"
OCCLUSION_REGIONS = ("hull", "obb", "aabb", "off")
PLATES = ("initial", "all")


def _fail(key: str, expected: str, value: Any, hint: str = "") -> UserInputError:
    return UserInputError(f"{WHERE}: {key} must be {expected}, got {value!r}{hint}")


def _int_at_least_1(key: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise _fail(key, "an int >= 1", value)


def _number(value: Any) -> bool:
    return (
        isinstance(value, int | float) and not isinstance(value, bool) and bool(np.isfinite(value))
    )


def _positive(key: str, value: Any) -> None:
    if not (_number(value) and value > 0):
        raise _fail(key, "a positive number", value)


def _at_least_0(key: str, value: Any, note: str = "") -> None:
    if not (_number(value) and value >= 0):
        raise _fail(key, f"a number >= 0{note}", value)


def _one_of(key: str, value: Any, choices: Sequence[str], hint: str = "") -> None:
    if value not in choices:
        raise _fail(key, f"one of {', '.join(choices)}", value, hint)


def filled[T](value: T | None, key: str) -> T:
    """The value of *preset* field ``key`` (``tracks__reacquire_mps``) of a resolved
    group; None there means the group did not come through `resolve`, refused naming it."""
    if value is None:
        raise TypeError(f"{WHERE}: {key} is None: resolve(preset, groups) fills preset fields")
    return value


@dataclass(frozen=True)
class BoxParams:
    """The target box of §3 and Eq. 1 (metres); its centre is at half the height."""

    width_m: float = 0.45
    depth_m: float = 0.45
    height_m: float = 1.75

    def __post_init__(self) -> None:
        for name in ("width_m", "depth_m", "height_m"):
            _positive(f"box__{name}", getattr(self, name))


@dataclass(frozen=True)
class FilterParams:
    """The particle filters (§3.1.4, Eq. 4 and 10).

    ``accel_std``: CWNA random acceleration in x and y, m/s²; ``smoothing``:
    exponential smoothing factor of the output (1: none).
    """

    accel_std: float = 5.0
    smoothing: float = 1.0


@dataclass(frozen=True)
class DetectionParams:
    """The on-line detection scan (§3.1.2, `common.detection.detect_on_floor`, shared
    with ``occupancy-kalman``).

    ``cell_m``, ``margin_m``: the floor grid over the tracking area;
    ``min_in_view``, ``occupancy_threshold``, ``min_cameras``,
    ``min_separation_m``, ``box_m`` (side of the detection box),
    ``explain_scale``, ``min_free``: the scan. ``legs_threshold``,
    ``legs_band_m``: a camera counts for a floor cell only while the slice
    ``legs_band_m`` (low, high) of its box is also this much foreground, or not
    in view; 0 is off (*preset*; not in the paper).
    """

    cell_m: float = 0.1
    margin_m: float = 0.6
    min_in_view: float = 0.5
    occupancy_threshold: float = 0.25
    min_cameras: int = 2
    min_separation_m: float = 0.5
    box_m: float = 0.25
    explain_scale: float = 1.6
    min_free: float = 0.4
    legs_threshold: float | None = None
    legs_band_m: tuple[float, float] = (0.45, 0.9)

    def __post_init__(self) -> None:
        _int_at_least_1("detection__min_cameras", self.min_cameras)
        legs = self.legs_threshold
        if legs is not None and not (_number(legs) and 0.0 <= legs <= 1.0):
            raise _fail("detection__legs_threshold", "in [0, 1] (0: off)", legs)
        band = self.legs_band_m
        if not (
            isinstance(band, Sequence)
            and len(band) == 2
            and all(_number(v) for v in band)
            and 0.0 <= band[0] < band[1]
        ):
            raise _fail("detection__legs_band_m", "[low, high] metres with 0 <= low < high", band)


@dataclass(frozen=True)
class TrackParams:
    """Association, support, births and drops (§3.1.2, §4.4).

    ``gate_m``: a detection this close to a filter's prediction is matched to
    it and supports it; ``reacquire_mps``: the gate widens by this times the
    time the scan was suspended (§4.3) since the filter's last match, and a
    filter matched beyond ``gate_m`` restarts on its detection (*preset*; 0: a
    fixed gate, the paper); ``detection_sigma_m``: std of the floor Gaussian
    with which the matched detection weighs the filter's particles (*preset*;
    0: off, the paper); ``duplicate_m``: two filters closer than this are one
    person; ``max_misses``: frames without support after which a target is
    dropped; ``n_init``: frames in a row a candidate needs to become a target;
    ``birth_scan``: newcomers from a second scan with the tracked targets
    explained; ``keep_out``: floor polygons ``[[[x, y], ...], ...]`` where no
    target is born.
    """

    gate_m: float = 0.6
    reacquire_mps: float | None = None
    detection_sigma_m: float | None = None
    duplicate_m: float = 0.3
    max_misses: int = 10
    n_init: int = 3
    birth_scan: bool = True
    keep_out: Sequence[Sequence[Sequence[float]]] = ()

    def __post_init__(self) -> None:
        for name in ("n_init", "max_misses"):
            _int_at_least_1(f"tracks__{name}", getattr(self, name))
        for name in ("gate_m", "duplicate_m"):
            _positive(f"tracks__{name}", getattr(self, name))
        for name in ("detection_sigma_m", "reacquire_mps"):
            value = getattr(self, name)
            if value is not None:
                _at_least_0(f"tracks__{name}", value, " (0: off)")
        self.keep_out_zones()

    def keep_out_zones(self) -> list[Any]:
        """``keep_out`` as `TrackingArea` polygons; a bad one is refused with its index."""
        if isinstance(self.keep_out, str | bytes) or not isinstance(self.keep_out, Sequence):
            raise _fail(
                "tracks__keep_out",
                "a list of floor polygons [[x, y], ...] in metres",
                self.keep_out,
            )
        if not self.keep_out:
            return []
        from pydantic import ValidationError

        from mhbench.scenario.room import TrackingArea

        zones = []
        for i, polygon in enumerate(self.keep_out):
            try:
                zones.append(TrackingArea.model_validate({"polygon": polygon}))
            except ValidationError as exc:
                raise UserInputError(
                    f"{WHERE}: tracks__keep_out[{i}]: expected a polygon of >= 3 (x, y) "
                    f"vertices in metres, got {polygon!r} ({exc.errors()[0]['msg']})"
                ) from None
        return zones


@dataclass(frozen=True)
class CueParams:
    """The colour and flow cues (§3, §3.1.1; `preprocess`, `appearance`, `likelihood`).

    ``flow``: ``dis``, ``farneback`` or ``none``; ``flow_scale``: its
    resolution. ``histogram_bins``: (hue, saturation) bins;
    ``histogram_parts``: bands per region (*preset*; 1: the paper's single
    histogram); ``histogram_scale``: grid of the histograms and motion
    integrals; ``foreground_cues``: histograms and flow means over foreground
    pixels (background in one extra bin).
    """

    flow: FlowMethod = "dis"
    flow_scale: float = 0.5
    histogram_bins: tuple[int, int] = (10, 10)
    histogram_parts: int | None = None
    histogram_scale: float = 0.25
    foreground_cues: bool = True


@dataclass(frozen=True)
class OcclusionParams:
    """The occlusion test (§3.1.3, Eq. 1-3): ``region`` ``hull``, ``obb`` (Eq. 3) or
    ``aabb``, or ``off`` (every view in frame weighs 1 and updates the appearance;
    *preset*)."""

    region: Region | Literal["off"] | None = None

    def __post_init__(self) -> None:
        if self.region is not None:
            hint = " (the string 'off', not False)" if isinstance(self.region, bool) else ""
            _one_of("occlusion__region", self.region, OCCLUSION_REGIONS, hint)


@dataclass(frozen=True)
class LikelihoodParams:
    """The colour and flow likelihoods (Eq. 6, 8; `likelihood.LikelihoodConfig`):
    ``colour_lambda``, ``flow_lambda`` and ``form`` (``gaussian``; ``paper_log`` is
    Eq. 6 as printed)."""

    colour_lambda: float = 0.1
    flow_lambda: float = 0.04
    form: Form = "gaussian"


@dataclass(frozen=True)
class FusionParams:
    """The fusion of the two likelihoods (Eq. 9) and the rule bank (§4.4, Eq. 17-18).

    ``form``: Eq. 9 as a weighted ``sum`` (as printed) or ``product``
    (*preset*); ``rule_bank``: weights from the rule bank, else ``w_colour``,
    ``w_flow`` for every target; ``rules``: the bank, ``{"good/good": [w_colour,
    w_flow], "good/bad": ..., "bad/good": ..., "bad/bad": ...}`` (*preset*);
    ``lost_redetect``: a target with both cues bad restarts at its next
    detection (else it keeps the colour cue); ``flow_min_speed`` (m/s,
    ``V_st``), ``flow_min_distance`` (m, ``d_min``), ``flow_min_angle_deg``
    (``theta_min``): the flow usability rule.
    """

    form: Fusion | None = None
    rule_bank: bool = True
    rules: Mapping[str, Sequence[float]] | None = None
    w_colour: float = 0.8
    w_flow: float = 0.2
    lost_redetect: bool = True
    flow_min_speed: float = 0.2
    flow_min_distance: float = 0.8
    flow_min_angle_deg: float = 30.0

    def __post_init__(self) -> None:
        if self.rules is not None:
            self.rule_table()

    def rule_table(self) -> Any:
        """``rules`` as a validated `fusion.FusionRules`."""
        from .fusion import FusionRules

        if not isinstance(self.rules, Mapping):
            raise UserInputError(
                f"{WHERE}: fusion__rules must be a mapping like "
                '{"good/good": [0.8, 0.2], "good/bad": [1, 0], "bad/good": [0.3, 0.7], '
                f'"bad/bad": [0, 0]}} or None, got {self.rules!r}'
            )
        try:
            return FusionRules(dict(self.rules))
        except UserInputError as e:
            raise UserInputError(f"{WHERE}: parameter fusion__rules: {e}") from None


@dataclass(frozen=True)
class AppearanceParams:
    """The reference histograms' update (§3.1.3): ``rate``, the update rate, and
    ``min_visible``, the visible share a view needs to update a reference or give
    the first one."""

    rate: float = 0.05
    min_visible: float = 0.9

    def __post_init__(self) -> None:
        if not (_number(self.min_visible) and 0.0 <= self.min_visible <= 1.0):
            raise _fail("appearance__min_visible", "in [0, 1]", self.min_visible)


@dataclass(frozen=True)
class LightingParams:
    """The lighting classifier (§4.1-4.2), read by the fusion rules and the light-change
    detector: ``model``, None (colour always usable, no change seen), ``"default"``
    (the shipped model) or a model file; ``every``: frames between
    classifications; ``confirm``: frames a new class must last to count as a change."""

    model: str | None = "default"
    every: int = 1
    confirm: int = 2

    def __post_init__(self) -> None:
        for name in ("every", "confirm"):
            _int_at_least_1(f"lighting__{name}", getattr(self, name))


@dataclass(frozen=True)
class BackgroundParams:
    """The background model (§3.1.1) and its update under light changes (§4.3).

    ``n_median_frames``: frames of the median background where no plate is
    given; ``plates``: ``initial`` (only the plate of the first frame's light,
    the paper) or ``all`` (the nearest plate each frame); ``update``: rebuild a
    camera's background on a light change (else keep it; a camera that no
    longer fits sits the scan out); ``rebuild_margin_m``: growth of the target
    boxes for the regions ``L(t)`` and the local masks; ``rebuild_max_s``:
    longest rebuild; ``rebuild_refresh``: retake every free pixel each frame of
    a rebuild (*preset*); ``relight``: keep out of a rebuild what differs from
    the previous empty background relit to the new light, and fill a timed-out
    rebuild from it (*preset*); ``max_foreground``: foreground share above
    which a camera's reference no longer fits the light (*preset*; 1: off);
    ``retake_appearance``: a camera's rebuild also drops every target's
    reference histogram in that camera (*preset*).
    """

    n_median_frames: int = 25
    plates: str = "initial"
    update: bool = True
    rebuild_margin_m: float = 0.15
    rebuild_max_s: float = 1.0
    rebuild_refresh: bool | None = None
    relight: bool | None = None
    max_foreground: float | None = None
    retake_appearance: bool | None = None

    def __post_init__(self) -> None:
        _one_of("background__plates", self.plates, PLATES)
        for name in ("rebuild_margin_m", "rebuild_max_s"):
            _at_least_0(f"background__{name}", getattr(self, name))
        share = self.max_foreground
        if share is not None and not (_number(share) and 0.0 < share <= 1.0):
            raise _fail("background__max_foreground", "in (0, 1]", share)


@dataclass(frozen=True)
class VerifierParams:
    """Person verification (not in the paper; `verifier`).

    ``model``: ``"default"`` (the model shipped, ``data/person_verifier.json``),
    the path of a model ``mhbench train-verifier`` wrote, or ``"off"``
    (*preset*); ``threshold``: a point is a person while its decision is above
    this; ``track_rate``: the rate of the running mean of a target's decisions;
    ``min_looks``: a target whose running mean is at or below ``threshold`` after
    this many verified frames goes; ``memory_s``: a point found not to be a person
    ``tracks__n_init`` frames in a row leaves its box's pixels explained in both
    scans for this long, seconds (0: off, the default: measured on dev scenarios, it
    costs births at the views' edges and gains nothing on the robot scenarios;
    docs/reference-tracker.md).
    """

    model: str | None = None
    threshold: float = 0.0
    track_rate: float = 0.2
    min_looks: int = 5
    memory_s: float = 0.0

    def __post_init__(self) -> None:
        if self.model is not None and not (isinstance(self.model, str) and self.model):
            raise _fail("verifier__model", '"default", "off" or a model path', self.model)
        if not _number(self.threshold):
            raise _fail("verifier__threshold", "a number", self.threshold)
        if not (_number(self.track_rate) and 0.0 < self.track_rate <= 1.0):
            raise _fail("verifier__track_rate", "in (0, 1]", self.track_rate)
        _int_at_least_1("verifier__min_looks", self.min_looks)
        _at_least_0("verifier__memory_s", self.memory_s)

    @property
    def on(self) -> bool:
        """Whether a model is used (a resolved group: ``model`` is not None)."""
        return filled(self.model, "verifier__model") != "off"


GROUPS: dict[str, type] = {
    "box": BoxParams,
    "filter": FilterParams,
    "detection": DetectionParams,
    "tracks": TrackParams,
    "cues": CueParams,
    "occlusion": OcclusionParams,
    "likelihood": LikelihoodParams,
    "fusion": FusionParams,
    "appearance": AppearanceParams,
    "lighting": LightingParams,
    "background": BackgroundParams,
    "verifier": VerifierParams,
    "fg": ForegroundParams,
}
"""Group key -> its dataclass, in the order of Fig. 1 (the foreground test last)."""


@dataclass(frozen=True)
class ReferenceConfig:
    """Every group with its *preset* fields filled (no None left where a preset sets one)."""

    box: BoxParams
    filter: FilterParams
    detection: DetectionParams
    tracks: TrackParams
    cues: CueParams
    occlusion: OcclusionParams
    likelihood: LikelihoodParams
    fusion: FusionParams
    appearance: AppearanceParams
    lighting: LightingParams
    background: BackgroundParams
    verifier: VerifierParams
    fg: ForegroundParams


def resolve(preset: str, groups: Mapping[str, Any]) -> ReferenceConfig:
    """The groups (key -> instance) with every preset field left at None set to
    ``preset``'s value (`presets.PRESETS`), checked across groups."""
    from .presets import preset_values

    changes: dict[str, dict[str, Any]] = {}
    for key, value in preset_values(preset).items():
        group, name = key.split("__")
        if getattr(groups[group], name) is None:
            changes.setdefault(group, {})[name] = value
    for group, cls in GROUPS.items():
        if not isinstance(groups[group], cls):
            raise UserInputError(
                f"{WHERE}: {group} must be a {cls.__name__}, got {groups[group]!r}"
            )
    config = ReferenceConfig(
        **{g: replace(groups[g], **changes[g]) if g in changes else groups[g] for g in GROUPS}
    )
    high = config.detection.legs_band_m[1]
    if high > config.box.height_m:
        raise UserInputError(
            f"{WHERE}: detection__legs_band_m must be [low, high] metres with 0 <= low < high "
            f"<= box__height_m ({config.box.height_m}), got {config.detection.legs_band_m!r}"
        )
    return config
