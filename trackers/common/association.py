"""Detections to tracks: a Hungarian assignment on floor distance, with a gate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Assignment", "associate"]


@dataclass(frozen=True)
class Assignment:
    """``matches``: (k, 2) int64 rows ``(track, detection)``; the rest unmatched, ascending."""

    matches: NDArray[np.int64]
    unmatched_tracks: NDArray[np.int64]
    unmatched_detections: NDArray[np.int64]


def associate(
    tracks_xy: ArrayLike, detections_xy: ArrayLike, gate_m: float | ArrayLike
) -> Assignment:
    """Match predicted track positions (n, 2) to detections (m, 2), metres.

    The assignment that pairs as many tracks as possible within ``gate_m``
    (Euclidean floor distance; one number, or (n,) one per track), and among
    those the smallest total distance
    (``scipy.optimize.linear_sum_assignment``; pairs beyond the gate cost so
    much that no such pair is ever preferred, and are dropped).
    """
    from scipy.optimize import linear_sum_assignment

    t = np.asarray(tracks_xy, dtype=np.float64).reshape(-1, 2)
    d = np.asarray(detections_xy, dtype=np.float64).reshape(-1, 2)
    if len(t) == 0 or len(d) == 0:
        empty = np.zeros((0, 2), dtype=np.int64)
        return Assignment(empty, np.arange(len(t)), np.arange(len(d)))
    dist = np.hypot(t[:, None, 0] - d[None, :, 0], t[:, None, 1] - d[None, :, 1])
    outside = dist > np.broadcast_to(np.asarray(gate_m, dtype=np.float64), (len(t),))[:, None]
    big = 1.0 + 2.0 * float(np.where(outside, 0.0, dist).sum())  # more than any in-gate total
    rows, cols = linear_sum_assignment(np.where(outside, big, dist))
    ok = ~outside[rows, cols]
    matches = np.column_stack([rows[ok], cols[ok]]).astype(np.int64)
    return Assignment(
        matches=matches,
        unmatched_tracks=np.setdiff1d(np.arange(len(t)), matches[:, 0]).astype(np.int64),
        unmatched_detections=np.setdiff1d(np.arange(len(d)), matches[:, 1]).astype(np.int64),
    )
