"""The per-target rows of the reference tracker's ``frame_trace_`` (the paper's figures).

`target_rows` evaluates the likelihood once more at each target's estimate:
the distances of Eq. 5 and 7, the log-likelihoods of Eq. 6 and 8, and Eq. 9
with this frame's weights and with the fixed ones ("without fusion").
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mhbench.frame_trace import TargetTrace

from .tracks import TrackTable

__all__ = ["TARGET_KEYS", "target_rows"]

TARGET_KEYS: tuple[str, ...] = tuple(TargetTrace.__annotations__)
"""The keys of one target's row, in order: `mhbench.frame_trace.TargetTrace`, which the
report reads."""


def target_rows(
    cameras: Sequence[Any],
    cues: list[Any],
    tracks: TrackTable,
    estimate: np.ndarray,
    seen: Any,
    size: np.ndarray,
    dt: float,
    config: Any,
    weights: tuple[np.ndarray, np.ndarray],
    fixed: tuple[float, float],
) -> list[dict[str, Any]]:
    """One row per target (`TARGET_KEYS`) at its ``estimate`` (T, 6): ``colour_distance``
    and ``flow_distance``, the Eq. 5 and Eq. 7 distances (means over the views, weighed
    like the likelihood); ``log_colour``, ``log_flow``, the Eq. 6 and Eq. 8
    log-likelihoods; ``log_fused``, Eq. 9 with this frame's ``weights`` (T,), (T,);
    ``log_fixed``, Eq. 9 with the ``fixed`` (w_colour, w_flow); None for a cue that is
    not computed. ``seen``: the occlusion test at the estimates; ``config``: the
    `likelihood.LikelihoodConfig`."""
    from .likelihood import evaluate, fuse, view_weights

    res = evaluate(
        cameras,
        cues,
        estimate[:, None, :],
        size,
        tracks.reference,
        tracks.valid,
        seen,
        dt,
        config,
        w_colour=1.0,
        w_flow=1.0,
    )
    views = view_weights(seen, config.occlusion_weighting)

    def mean(d: np.ndarray | None, w: np.ndarray) -> list[float | None]:
        if d is None:
            return [None] * len(estimate)
        d, w = d[:, 0, :], np.where(np.isfinite(d[:, 0, :]), w, 0.0)
        total = w.sum(axis=1)
        value = np.where(w > 0, d, 0.0).sum(axis=1) / np.maximum(total, 1e-12)
        return [float(v) if n > 0 else None for v, n in zip(value, total, strict=True)]

    def column(a: np.ndarray | None) -> list[float | None]:
        return [None] * len(estimate) if a is None else [float(v) for v in a[:, 0]]

    w_colour, w_flow = weights
    lc, lf = res.log_colour, res.log_flow
    fused = fuse(lc, lf, w_colour, w_flow, config.fusion)
    unfused = fuse(lc, lf, float(fixed[0]), float(fixed[1]), config.fusion)
    rows = zip(
        tracks.ids,
        mean(res.colour_distance, views * tracks.valid),
        mean(res.flow_distance, views),
        column(lc),
        column(lf),
        column(fused),
        column(unfused),
        w_colour,
        w_flow,
        tracks.lost,
        strict=True,
    )
    return [
        dict(zip(TARGET_KEYS, (int(i), *values, float(wc), float(wf), bool(lost)), strict=True))
        for i, *values, wc, wf, lost in rows
    ]
