"""New targets from the on-line detection (§3.1.2): newcomers, candidates, births.

A detection no filter took is a newcomer where the birth scan
(``tracks__birth_scan``) finds someone outside every tracked target's
region, away from the targets and outside every ``tracks__keep_out``
polygon; `Births` follows the newcomers as candidates, and one seen
``tracks__n_init`` frames in a row is born.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .light_change import Regions
from .params import TrackParams

__all__ = ["Births", "newcomers"]


def newcomers(
    free: np.ndarray,
    estimate: np.ndarray,
    scan: Any,
    masks: list[np.ndarray],
    usable: np.ndarray,
    regions: Regions,
    params: TrackParams,
    min_separation_m: float,
    zones: list[Any],
) -> np.ndarray:
    """Floor points (k, 2) where someone no filter tracks may stand, from the
    detections ``free`` (k', 2) no filter took, the filters' ``estimate`` (T, 6), this
    frame's foreground ``masks`` and the (C,) bool cameras ``usable`` for the
    `DetectionScan` ``scan``.

    With ``birth_scan`` the scan runs again with every tracked target's region
    explained from the start (§3.1.2: "cells taken by existing targets"): a newcomer
    is seen in ``min_cameras`` cameras outside them, a ghost where the lines of sight
    of tracked people cross is not; its points are left out closer than
    ``duplicate_m`` to a target (one track on two people walking side by side
    splits), the others closer than ``min_separation_m``. Points inside one of the
    keep-out ``zones`` (`TrackingArea`) go too.
    """
    keep_off = min_separation_m
    if len(free) and len(estimate) and params.birth_scan:
        keep_off = params.duplicate_m  # seen outside every tracked region already
        taken = regions(0.0, 0.0)
        free = scan(masks, [r | ~u for r, u in zip(taken, usable, strict=True)]).xy
    if len(free) and len(estimate):  # not on top of a target that took another detection
        gap = np.hypot(*(free[:, None, :] - estimate[None, :, :2]).transpose(2, 0, 1))
        free = free[gap.min(axis=1) >= keep_off]
    for zone in zones:
        free = free[~zone.contains(free)]
    return free


class Births:
    """The candidates: floor points (K, 2) and the frames in a row each was seen (K,)."""

    def __init__(self, n_init: int, gate_m: float) -> None:
        self.n_init = n_init
        self.gate_m = gate_m
        self.candidates = np.zeros((0, 2))
        self.hits = np.zeros(0, dtype=np.int64)

    def update(self, free: np.ndarray) -> np.ndarray:
        """This frame's newcomers ``free`` (k, 2) matched to the candidates within
        ``gate_m``; returns the floor points (b, 2) of those now seen ``n_init`` frames
        in a row (they leave the candidates), the others stay (unmatched candidates go)."""
        from mhbench.trackers.common import associate

        a = associate(self.candidates, free, self.gate_m)
        t, d = a.matches[:, 0], a.matches[:, 1]
        hits = np.concatenate([self.hits[t] + 1, np.ones(len(a.unmatched_detections))])
        xy = np.concatenate([free[d], free[a.unmatched_detections]])
        born = hits >= self.n_init
        self.candidates, self.hits = xy[~born], hits[~born].astype(np.int64)
        return xy[born]
