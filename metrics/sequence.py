"""One sequence prepared for scoring: ids per frame and their similarity, computed once.

Distances are on the ground plane (x, y) by default, or in 3D; similarity
is ``max(0, 1 - d / (2 * threshold))``, so a distance of exactly
``threshold`` metres has similarity 0.5, TrackEval's matching threshold.
Ids are renumbered 0..n-1 (sorted) per sequence, as TrackEval does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd

__all__ = ["SequenceData", "prepare_sequence", "similarity_from_distance"]


def similarity_from_distance(d: np.ndarray, threshold_m: float) -> np.ndarray:
    """``max(0, 1 - d / (2 * threshold_m))`` elementwise; ``d`` metres."""
    return np.maximum(0.0, 1.0 - np.asarray(d, dtype=np.float64) / (2.0 * threshold_m))


@dataclass(frozen=True)
class SequenceData:
    """Per frame: ``gt_ids[t]`` (g,), ``tracker_ids[t]`` (k,) int arrays (renumbered) and
    ``similarity[t]`` (g, k) float; ``distance[t]`` (g, k) metres."""

    gt_ids: tuple[np.ndarray, ...]
    tracker_ids: tuple[np.ndarray, ...]
    similarity: tuple[np.ndarray, ...]
    distance: tuple[np.ndarray, ...]
    num_gt_ids: int
    num_tracker_ids: int
    threshold_m: float
    gt_id_values: tuple[int, ...] = ()
    """Original ground-truth id of each renumbered id."""
    tracker_id_values: tuple[int, ...] = ()
    """Original predicted id of each renumbered id."""

    @property
    def num_frames(self) -> int:
        """Frames in the sequence."""
        return len(self.gt_ids)

    @property
    def num_gt_dets(self) -> int:
        """Ground-truth rows over all frames."""
        return sum(len(g) for g in self.gt_ids)

    @property
    def num_tracker_dets(self) -> int:
        """Predicted rows over all frames."""
        return sum(len(k) for k in self.tracker_ids)


def prepare_sequence(
    gt: pd.DataFrame,
    pred: pd.DataFrame,
    n_frames: int,
    threshold_m: float = 0.5,
    space: Literal["ground_plane", "3d"] = "ground_plane",
) -> SequenceData:
    """Ids and similarities of one sequence from ``frame, target_id, x, y, z`` tables."""
    cols = ["x", "y"] if space == "ground_plane" else ["x", "y", "z"]
    gt_map = {v: i for i, v in enumerate(np.sort(gt["target_id"].unique()))}
    tr_map = {v: i for i, v in enumerate(np.sort(pred["target_id"].unique()))}
    g_by = dict(iter(gt.groupby("frame")))
    p_by = dict(iter(pred.groupby("frame")))
    empty = pd.DataFrame(columns=["target_id", *cols])
    gt_ids, tr_ids, sims, dists = [], [], [], []
    for f in range(n_frames):
        g = g_by.get(f, empty)
        p = p_by.get(f, empty)
        gp = g[cols].to_numpy(dtype=np.float64)
        pp = p[cols].to_numpy(dtype=np.float64)
        d = (
            np.linalg.norm(gp[:, None, :] - pp[None, :, :], axis=-1)
            if len(gp) and len(pp)
            else (np.zeros((len(gp), len(pp))))
        )
        gt_ids.append(np.array([gt_map[v] for v in g["target_id"]], dtype=np.int64))
        tr_ids.append(np.array([tr_map[v] for v in p["target_id"]], dtype=np.int64))
        dists.append(d)
        sims.append(similarity_from_distance(d, threshold_m))
    return SequenceData(
        tuple(gt_ids),
        tuple(tr_ids),
        tuple(sims),
        tuple(dists),
        len(gt_map),
        len(tr_map),
        threshold_m,
        tuple(int(v) for v in gt_map),
        tuple(int(v) for v in tr_map),
    )
