"""Likelihood of the particles (paper §3.1.4, Eq. 5-9), vectorised over particles x cameras.

For every particle (a box-centre hypothesis with a velocity) and camera:

- **colour** (Eq. 5): the Bhattacharyya distance ``B`` between the H-S
  histogram of the hypothesis's image region (the axis-aligned bounds of its
  projected box, queried from an `IntegralHistogram`) and the target's
  reference histogram in that camera (`BinnedImage.integral` builds one
  integral histogram per target and camera over the window its particles
  span, so the cost follows the targets' image area, not the image size);
- **optical flow** (Eq. 7): the distance ``F`` between the hypothesis's
  projected motion (its centre's projection now minus one frame earlier,
  ``position - velocity * dt``) and the mean observed motion in its region
  (an integral image of the `MotionField`, optionally over foreground pixels
  only), divided by the region's height in pixels, so that ``F`` is
  dimensionless and the same at every image resolution (a person walking at
  1.4 m/s seen at 15 frames/s moves about 5% of their height per frame).
  Eq. 7 is written as a Bhattacharyya distance between flow histograms ``f``
  and ``f*``, but the text describes a comparison of the hypothesis's motion
  vector with the motion vectors in its region, which is what is computed.

Per-view distances are combined over the C cameras, each view weighted by how
much of the target it sees (its visible fraction times its in-frame
fraction from the occlusion test, §3.1.3: occluded views weigh less), or by
1 for every view in frame when ``occlusion_weighting`` is off.

**Eq. 6 and 8.** The paper writes ``P ∝ exp(-Σ_M log(B²/λ))`` and calls it a
Gaussian model of the residual. As printed it is ``Π_M λ / B²``, a power
law that diverges as ``B -> 0`` and whose ranking of hypotheses does not
depend on λ; a Gaussian in the distance is ``exp(-Σ_M B²/λ)`` (Pérez et al.
2002, whose histogram likelihood this is). ``form="gaussian"`` (the default)
is that reading; ``form="paper_log"`` evaluates the formula as printed, with
distances clipped below at ``min_distance``.

**Eq. 9.** The global likelihood is printed as ``W_col P_col + W_flow P_flow``
(``fusion="sum"``, evaluated in log space), a mixture: a hypothesis that
either cue explains scores well. The flow cue compares motions, which are
alike for every hypothesis on the same moving person, so in the sum it
lifts them all and washes out the colour cue's localisation. Independent
cues multiply (``fusion="product"``, ``P_col^W_col P_flow^W_flow``, the
default). Either modality is switched off by giving it weight 0, and the
flow is left out whenever no motion field exists (the first frame, or the
flow method ``none``).

The forms and fusions are measured in docs/reference-tracker.md ("Module
choices, measured").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from mhbench.camera import Camera
from mhbench.errors import MhbenchError, UserInputError
from mhbench.trackers.common.scratch import scratch

from .appearance import (
    BinnedImage,
    IntegralHistogram,
    band_rects,
    cell_ranges,
    range_windows,
    rect_corners,
    sum_rects,
)
from .occlusion import OcclusionResult, bounding_rects, box_vertices, project_vertices
from .preprocess import MotionField

__all__ = [
    "FORMS",
    "FUSIONS",
    "CameraCues",
    "LikelihoodConfig",
    "LikelihoodResult",
    "MotionIntegral",
    "colour_distances",
    "evaluate",
    "flow_distances",
    "fuse",
    "hypothesis_motion",
    "hypothesis_rects",
    "log_likelihood",
    "view_weights",
]

Form = Literal["gaussian", "paper_log"]
Fusion = Literal["sum", "product"]
FORMS: tuple[str, ...] = ("gaussian", "paper_log")
FUSIONS: tuple[str, ...] = ("sum", "product")


@dataclass(frozen=True)
class LikelihoodConfig:
    """Parameters of Eq. 6, 8 and 9.

    ``colour_lambda``: λ of Eq. 6, in units of ``B²`` (the default 0.1 makes
    a hypothesis with ``B = 0.4`` in one view e^-1.6 as likely as a perfect
    match; see docs/reference-tracker.md, "Module choices, measured").
    ``flow_lambda``: λ of Eq. 8, in units of ``F²`` (0.04: a motion
    mismatch of 20% of the box height per frame in one view costs e^-1; the
    mean flow over a box is diluted by limbs and neighbours; a much smaller
    λ lets the flow cue pull the filters off their targets). ``form``:
    ``gaussian`` or ``paper_log``. ``fusion``: ``product`` or ``sum`` (Eq. 9
    as printed). ``occlusion_weighting``: weigh views by their visible
    fraction (True) or equally (False). ``min_distance``: lower clip of
    distances in the ``paper_log`` form.
    """

    colour_lambda: float = 0.1
    flow_lambda: float = 0.04
    form: Form = "gaussian"
    fusion: Fusion = "product"
    occlusion_weighting: bool = True
    min_distance: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("colour_lambda", "flow_lambda", "min_distance"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise UserInputError(f"likelihood {name}: expected a number > 0, got {value!r}")
        if self.form not in FORMS:
            raise UserInputError(
                f"likelihood form: expected one of {', '.join(FORMS)}, got {self.form!r}"
            )
        if self.fusion not in FUSIONS:
            raise UserInputError(
                f"likelihood fusion: expected one of {', '.join(FUSIONS)}, got {self.fusion!r}"
            )


class MotionIntegral:
    """Integral images of a `MotionField`: the mean motion in any rectangle in O(1).

    ``mask``: optional (H, W) full-resolution foreground mask (non-zero:
    foreground); the mean is then over foreground pixels only. ``scale``:
    the field is area-averaged down to this fraction of the image size
    first (when coarser than the field), since only means over boxes are
    asked for; every cell then holds the mean motion of the foreground in
    it and the foreground's share as its weight.
    """

    def __init__(
        self, motion: MotionField, mask: np.ndarray | None = None, scale: float = 0.25
    ) -> None:
        import cv2

        flow = motion.flow.astype(np.float32, copy=False)
        h, w = flow.shape[:2]
        H, W = motion.image_shape
        if mask is not None and mask.shape != (H, W):
            raise MhbenchError(
                f"MotionIntegral: mask shape {mask.shape} is not the image's {(H, W)}"
            )
        size = (max(1, round(W * scale)), max(1, round(H * scale)))
        if scale >= motion.scale:
            scale, size = motion.scale, (w, h)

        def shrink(a: np.ndarray) -> np.ndarray:
            if a.shape[:2] == (size[1], size[0]):
                return a
            return cv2.resize(a, size, interpolation=cv2.INTER_AREA)

        if mask is None:
            weighted, weight = shrink(flow), np.ones((size[1], size[0]), dtype=np.float32)
        else:
            # the temporaries in scratch arrays (fresh ones cost page faults)
            share = scratch("motion mask", mask.shape, np.float32)
            np.not_equal(mask, 0, out=share, casting="unsafe")
            fine = scratch("motion share", (h, w), np.float32)
            cv2.resize(share, (w, h), dst=fine, interpolation=cv2.INTER_AREA)
            # (the weights stacked per channel: 5x faster than broadcasting a trailing axis)
            both = np.stack([fine, fine], axis=-1, out=scratch("motion 2", (h, w, 2), np.float32))
            product = np.multiply(flow, both, out=scratch("motion product", (h, w, 2), np.float32))
            weighted, weight = shrink(product), shrink(fine)
        layers = cv2.merge([weighted, weight])  # np.dstack's values, 0.03 against 0.15 ms
        table = cv2.integral(layers, sdepth=cv2.CV_64F)  # (h'+1, w'+1, 3)
        self.shape = layers.shape[:2]
        self.scale = scale
        self.table = table.reshape(-1, 3)

    def mean(self, rects: np.ndarray) -> np.ndarray:
        """Mean motion (R, 2) px/frame in rectangles (R, 4) ``(x0, y0, x1, y1)``; 0 where empty."""
        ranges = cell_ranges(rects, self.scale, self.shape)
        sums = sum_rects(self.table, rect_corners(ranges, (0, 0, *self.shape)))
        count = sums[:, 2:3]
        return np.where(count > 1e-6, sums[:, :2] / np.maximum(count, 1e-6), 0.0)


@dataclass(frozen=True)
class CameraCues:
    """One camera's query structures for one frame: its `BinnedImage` and, when a
    motion field exists, its `MotionIntegral`."""

    image: BinnedImage
    motion: MotionIntegral | None = None


def hypothesis_rects(
    cameras: Sequence[Camera], positions: np.ndarray, sizes: ArrayLike
) -> np.ndarray:
    """Axis-aligned image regions (C, T, n, 4) of T x n box hypotheses, pixels.

    ``positions``: (T, n, 3) box centres, metres; ``sizes``: (T, 3) or (3,)
    ``(width, depth, height)`` per target (boxes face world +x).
    """
    T, n = positions.shape[:2]
    size = np.broadcast_to(np.asarray(sizes, dtype=np.float64), (T, 3))
    per_particle = np.repeat(size, n, axis=0)
    uv = project_vertices(cameras, box_vertices(positions.reshape(-1, 3), per_particle))
    return bounding_rects(uv).reshape(len(cameras), T, n, 4)


def hypothesis_motion(cameras: Sequence[Camera], states: np.ndarray, dt: float) -> np.ndarray:
    """Projected motion (C, T, n, 2) px/frame of hypotheses (T, n, 6) over the last ``dt`` s.

    The centre's projection now minus that of ``position - velocity * dt``.
    """
    now = states[..., :3].reshape(-1, 3)
    before = now - states[..., 3:].reshape(-1, 3) * dt
    shape = (*states.shape[:2], 2)
    return np.stack([(cam.project(now) - cam.project(before)).reshape(shape) for cam in cameras])


def colour_distances(
    cues: Sequence[CameraCues],
    rects: np.ndarray,
    reference: np.ndarray,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 5 per hypothesis and camera: Bhattacharyya distances (T, n, C) in [0, 1].

    ``rects``: (C, T, n, 4) from `hypothesis_rects`; ``reference``: (T, C, L)
    reference vectors (`BinnedImage.histograms`). With several parts the
    coefficient is the mean of the parts' coefficients. An empty region
    (outside the image, or no counted pixel) has distance 1. ``active``:
    optional (T, C) bool; other views are not computed (NaN).

    Per target and camera one `IntegralHistogram` is built, over the window
    its particles span and over only the bins where its reference is
    non-zero (the others add nothing to ``Σ sqrt(q* p)``).
    """
    C, T, n = rects.shape[:3]
    out = np.full((T, n, C), np.nan)
    for m, cue in enumerate(cues):
        image = cue.image
        k = image.config.parts
        bands = band_rects(rects[m].reshape(-1, 4), k).reshape(T, n * k, 4)
        ranges = cell_ranges(bands, image.config.scale, image.bins.shape)  # (T, n k, 4)
        windows = range_windows(ranges)
        for t in range(T):
            if active is not None and not active[t, m]:
                continue
            q = reference[t, m].reshape(k, -1) * k  # each part's own normalised histogram
            support = np.flatnonzero(q.max(axis=0) > 0.0)
            sums = _range_counts(image, windows[t], ranges[t], support).reshape(n, k, -1)
            total = sums[..., -1]
            # Σ sqrt(q*_k p_k) with p_k = counts / total, without normalising each histogram
            coef = np.einsum("nkb,kb->nk", np.sqrt(sums[..., :-1]), np.sqrt(q[:, support]))
            coef /= np.sqrt(np.where(total > 0.0, total, 1.0))
            out[t, :, m] = np.sqrt(np.clip(1.0 - coef.mean(axis=-1), 0.0, 1.0))
    return out


_DIRECT_RANGES = 8
"""Up to this many cell ranges `_range_counts` counts directly (a tracker's trace: one
hypothesis per target, 2 bands), in ~0.06 against ~0.25 ms for an integral histogram."""


def _range_counts(
    image: BinnedImage, window: np.ndarray, ranges: np.ndarray, bins: np.ndarray
) -> np.ndarray:
    """Counts (R, K + 1) float64 of the ``bins`` (K,) in cell ranges (R, 4) within
    ``window`` (4,), then of every counted cell: `IntegralHistogram.range_sums`, or for a
    few ranges the same integers counted cell by cell."""
    if len(ranges) > _DIRECT_RANGES:
        return IntegralHistogram(image, tuple(window.tolist()), bins).range_sums(ranges)
    n_bins = image.config.n_bins
    r0, c0, r1, c1 = window.tolist()
    inside = image.bins[r0:r1, c0:c1]  # as the integral sees it: cells outside do not count
    out = np.zeros((len(ranges), len(bins) + 1))
    for i, (a0, b0, a1, b1) in enumerate(np.asarray(ranges).tolist()):
        a0, b0 = min(max(a0 - r0, 0), r1 - r0), min(max(b0 - c0, 0), c1 - c0)
        a1, b1 = max(min(a1 - r0, r1 - r0), a0), max(min(b1 - c0, c1 - c0), b0)
        counts = np.bincount(inside[a0:a1, b0:b1].ravel(), minlength=256)
        out[i, :-1] = counts[bins]
        out[i, -1] = counts[:n_bins].sum()
    return out


def flow_distances(
    cues: Sequence[CameraCues], rects: np.ndarray, predicted: np.ndarray
) -> np.ndarray:
    """Flow distance ``F`` (T, n, C) per hypothesis and camera (module docstring).

    ``rects``: (C, T, n, 4); ``predicted``: (C, T, n, 2) from
    `hypothesis_motion`. NaN for cameras without a motion field or where the
    projected motion is undefined.
    """
    C, T, n = rects.shape[:3]
    out = np.full((T, n, C), np.nan)
    for m, cue in enumerate(cues):
        if cue.motion is None:
            continue
        r = rects[m].reshape(-1, 4)
        observed = cue.motion.mean(r).reshape(T, n, 2)
        height = np.maximum(rects[m, ..., 3] - rects[m, ..., 1], 1.0)
        out[..., m] = np.linalg.norm(predicted[m] - observed, axis=-1) / height
    return out


def view_weights(occlusion: OcclusionResult, occlusion_weighting: bool = True) -> np.ndarray:
    """Weight (T, C) of each target's view: visible x in-frame fraction, or 1 where in frame."""
    if occlusion_weighting:
        return occlusion.weight
    return (occlusion.in_frame_fraction > 0.0).astype(np.float64)


def log_likelihood(
    distances: np.ndarray,
    weights: np.ndarray,
    lam: float,
    form: Form = "gaussian",
    min_distance: float = 1e-3,
) -> np.ndarray:
    """Eq. 6 / 8: log-likelihood (T, n) from distances (T, n, C) and view weights (T, C).

    ``gaussian``: ``-Σ_m w_m d_m² / λ``; ``paper_log``: ``-Σ_m w_m log(d_m² /
    λ)`` with ``d`` clipped to ``min_distance``. Views with weight 0 or a NaN
    distance do not count; with none counting the result is 0 (no information).
    """
    w = np.broadcast_to(weights[:, None, :], distances.shape)
    use = (w > 0.0) & np.isfinite(distances)
    d = np.where(use, distances, 1.0)
    if form == "gaussian":
        terms = d * d / lam
    elif form == "paper_log":
        dc = np.maximum(d, min_distance)
        terms = np.log(dc * dc / lam)
    else:
        raise UserInputError(f"likelihood form: expected one of {', '.join(FORMS)}, got {form!r}")
    return -np.where(use, w * terms, 0.0).sum(axis=-1)


def fuse(
    log_colour: np.ndarray | None,
    log_flow: np.ndarray | None,
    w_colour: ArrayLike = 0.5,
    w_flow: ArrayLike = 0.5,
    fusion: Fusion = "sum",
) -> np.ndarray:
    """Eq. 9: the global log-likelihood (T, n) of the per-modality ones (T, n).

    ``w_colour``, ``w_flow``: scalars or per-target (T,) weights (normalised
    here to sum 1). A modality given as None, or with weight 0 for a target,
    is left out for it; with both left out the result is 0 (no information).
    """
    shape = next((a.shape for a in (log_colour, log_flow) if a is not None), None)
    if shape is None:
        raise MhbenchError("fuse: at least one modality is needed")
    wc = np.broadcast_to(np.asarray(w_colour, dtype=np.float64), shape[:1]).copy()
    wf = np.broadcast_to(np.asarray(w_flow, dtype=np.float64), shape[:1]).copy()
    if np.any(wc < 0) or np.any(wf < 0):
        raise UserInputError(f"fusion weights must be >= 0, got {wc.tolist()}, {wf.tolist()}")
    if log_colour is None:
        wc[:] = 0.0
    if log_flow is None:
        wf[:] = 0.0
    total = wc + wf
    wc = np.where(total > 0, wc / np.where(total > 0, total, 1.0), 0.0)[:, None]
    wf = np.where(total > 0, wf / np.where(total > 0, total, 1.0), 0.0)[:, None]
    lc = np.zeros(shape) if log_colour is None else log_colour
    lf = np.zeros(shape) if log_flow is None else log_flow
    if fusion == "product":
        return wc * lc + wf * lf
    if fusion != "sum":
        raise UserInputError(f"fusion: expected one of {', '.join(FUSIONS)}, got {fusion!r}")
    with np.errstate(divide="ignore"):
        a = np.where(wc > 0, np.log(wc) + lc, -np.inf)
        b = np.where(wf > 0, np.log(wf) + lf, -np.inf)
    return np.where(total[:, None] > 0, np.logaddexp(a, b), 0.0)


@dataclass(frozen=True)
class LikelihoodResult:
    """Everything one evaluation computed, for the tracker and for diagnostics.

    ``log_global``: (T, n) the fused log-likelihood (Eq. 9); ``log_colour``,
    ``log_flow``: (T, n) per modality (None when left out);
    ``colour_distance``, ``flow_distance``: (T, n, C) Eq. 5 / 7 distances;
    ``rects``: (C, T, n, 4) the hypotheses' image regions.
    """

    log_global: np.ndarray
    log_colour: np.ndarray | None
    log_flow: np.ndarray | None
    colour_distance: np.ndarray | None
    flow_distance: np.ndarray | None
    rects: np.ndarray


def evaluate(
    cameras: Sequence[Camera],
    cues: Sequence[CameraCues],
    states: np.ndarray,
    sizes: ArrayLike,
    reference: np.ndarray,
    reference_valid: np.ndarray,
    occlusion: OcclusionResult,
    dt: float,
    config: LikelihoodConfig | None = None,
    *,
    w_colour: ArrayLike = 0.5,
    w_flow: ArrayLike = 0.5,
) -> LikelihoodResult:
    """The likelihood of every particle (Eq. 5-9).

    ``states``: (T, n, 6) particles; ``sizes``: (T, 3) or (3,) box sizes;
    ``reference``: (T, C, B) reference histograms; ``reference_valid``: (T,
    C) bool (views without a reference do not count in the colour term);
    ``occlusion``: the occlusion test of the targets' current estimates (its
    `view_weights` weigh the views, per ``config.occlusion_weighting``);
    ``dt``: frame interval, s;
    ``w_colour``, ``w_flow``: Eq. 9 weights, scalars or (T,).
    """
    config = config or LikelihoodConfig()
    if len(cues) != len(cameras):
        raise MhbenchError(f"likelihood: {len(cameras)} cameras but {len(cues)} cue sets")
    rects = hypothesis_rects(cameras, states[..., :3], sizes)
    view_weight = view_weights(occlusion, config.occlusion_weighting)
    use_colour = np.any(np.asarray(w_colour) > 0)
    use_flow = np.any(np.asarray(w_flow) > 0) and any(c.motion is not None for c in cues)
    colour_d = flow_d = log_c = log_f = None
    if use_colour:
        weight = view_weight * reference_valid
        colour_d = colour_distances(cues, rects, reference, weight > 0.0)
        log_c = log_likelihood(
            colour_d, weight, config.colour_lambda, config.form, config.min_distance
        )
    if use_flow:
        flow_d = flow_distances(cues, rects, hypothesis_motion(cameras, states, dt))
        log_f = log_likelihood(
            flow_d, view_weight, config.flow_lambda, config.form, config.min_distance
        )
    if log_c is None and log_f is None:
        log_g = np.zeros(states.shape[:2])
    else:
        log_g = fuse(log_c, log_f, w_colour, w_flow, config.fusion)
    return LikelihoodResult(log_g, log_c, log_f, colour_d, flow_d, rects)
