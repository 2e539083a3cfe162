"""Test sequences for the metrics, and the same sequence in TrackEval's input format."""

from __future__ import annotations

import numpy as np
import pandas as pd

from mhbench.metrics import SequenceData


def random_sequence(
    rng: np.random.Generator, n_frames: int = 40
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Walking targets; a tracker with noise, misses, false positives and identity swaps."""
    n_targets = int(rng.integers(1, 6))
    start = rng.uniform(-2, 2, size=(n_targets, 2))
    vel = rng.uniform(-0.1, 0.1, size=(n_targets, 2))
    alive = [
        (int(a), int(a + rng.integers(5, n_frames)))
        for a in rng.integers(0, n_frames // 2, n_targets)
    ]
    gt, pred = [], []
    mapping = {t: 100 + 7 * t for t in range(n_targets)}
    for f in range(n_frames):
        if rng.random() < 0.08 and n_targets >= 2:  # an identity swap in the tracker
            a, b = rng.choice(n_targets, 2, replace=False)
            mapping[a], mapping[b] = mapping[b], mapping[a]
        for t in range(n_targets):
            if not alive[t][0] <= f < alive[t][1]:
                continue
            x, y = start[t] + f * vel[t]
            gt.append((f, t + 3, x, y, 0.9))
            if rng.random() < 0.85:  # detected, with noise up to beyond the threshold
                nx, ny = rng.normal(0, 0.25, 2)
                pred.append((f, mapping[t], x + nx, y + ny, 0.9))
        for _ in range(int(rng.poisson(0.3))):  # false positives
            pred.append((f, int(rng.integers(500, 505)), *rng.uniform(-2, 2, 2), 0.9))
    cols = ["frame", "target_id", "x", "y", "z"]
    pred_df = pd.DataFrame(pred, columns=cols).drop_duplicates(["frame", "target_id"])
    return pd.DataFrame(gt, columns=cols), pred_df


def trackeval_data(seq: SequenceData) -> dict:
    """``seq`` as the dict TrackEval's metrics' ``eval_sequence`` takes."""
    return {
        "num_timesteps": seq.num_frames,
        "num_gt_ids": seq.num_gt_ids,
        "num_tracker_ids": seq.num_tracker_ids,
        "num_gt_dets": seq.num_gt_dets,
        "num_tracker_dets": seq.num_tracker_dets,
        "gt_ids": list(seq.gt_ids),
        "tracker_ids": list(seq.tracker_ids),
        "similarity_scores": list(seq.similarity),
    }


def lattice_sequence(
    rng: np.random.Generator, n_frames: int = 30
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Corner cases: every position on a 0.25 m lattice, so many distances equal the 0.5 m
    threshold exactly and several candidates tie; frames without ground truth, without
    predictions or without either; predicted ids drawn from a small pool (reused by other
    targets) and ids that appear in a single frame."""
    cols = ["frame", "target_id", "x", "y", "z"]
    gt, pred = [], []
    for f in range(n_frames):
        kind = rng.random()
        cells = rng.choice(36, size=int(rng.integers(1, 5)), replace=False)
        if kind >= 0.1:  # 10% of frames without ground truth
            for t, c in enumerate(cells):
                gt.append((f, 1 + t, 0.25 * (c % 6), 0.25 * (c // 6), 0.9))
        if 0.1 <= kind < 0.2:  # another 10% without predictions
            continue
        pool = rng.permutation(6)
        for k, c in enumerate(cells):
            dx, dy = rng.integers(-2, 3, size=2)  # 0, 0.25 or 0.5 m along each axis
            tid = int(pool[k]) if rng.random() < 0.8 else 1000 + f  # or seen only now
            pred.append((f, tid, 0.25 * (c % 6 + dx), 0.25 * (c // 6 + dy), 0.9))
    return (
        pd.DataFrame(gt, columns=cols),
        pd.DataFrame(pred, columns=cols).drop_duplicates(["frame", "target_id"]),
    )
