"""CLEAR MOT equals TrackEval 1.3.0 on every field; hand-computed cases for the rules."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mhbench.metrics import clear, combine_clear, prepare_sequence

trackeval_clear = pytest.importorskip("trackeval.metrics.clear")


def _random_sequence(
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


def _trackeval(seq) -> dict:
    data = {
        "num_timesteps": seq.num_frames,
        "num_gt_ids": seq.num_gt_ids,
        "num_tracker_ids": seq.num_tracker_ids,
        "num_gt_dets": seq.num_gt_dets,
        "num_tracker_dets": seq.num_tracker_dets,
        "gt_ids": list(seq.gt_ids),
        "tracker_ids": list(seq.tracker_ids),
        "similarity_scores": list(seq.similarity),
    }
    metric = trackeval_clear.CLEAR({"THRESHOLD": 0.5, "PRINT_CONFIG": False})
    return metric, metric.eval_sequence(data)


FIELDS = {  # TrackEval field -> ours
    "CLR_TP": "tp",
    "CLR_FN": "fn",
    "CLR_FP": "fp",
    "IDSW": "idsw",
    "MT": "mt",
    "PT": "pt",
    "ML": "ml",
    "Frag": "frag",
    "MOTA": "mota",
    "MODA": "moda",
    "MOTP": "motp",
    "CLR_Re": "recall",
    "CLR_Pr": "precision",
}


@pytest.mark.parametrize("seed", range(40))
def test_equals_trackeval(seed: int) -> None:
    rng = np.random.default_rng(seed)
    gt, pred = _random_sequence(rng)
    seq = prepare_sequence(gt, pred, 40)
    _, want = _trackeval(seq)
    got = clear(seq)
    for theirs, ours in FIELDS.items():
        assert getattr(got, ours) == pytest.approx(float(want[theirs]), abs=1e-9), theirs


def test_combining_sequences_equals_trackeval() -> None:
    rng = np.random.default_rng(99)
    seqs = [prepare_sequence(*_random_sequence(rng), 40) for _ in range(4)]
    metric = None
    per = {}
    for i, s in enumerate(seqs):
        metric, per[i] = _trackeval(s)
    want = metric.combine_sequences(per)
    got = combine_clear(clear(s) for s in seqs)
    for theirs, ours in FIELDS.items():
        assert getattr(got, ours) == pytest.approx(float(want[theirs]), abs=1e-9), theirs


def test_hand_computed_identity_switch_and_fragment() -> None:
    cols = ["frame", "target_id", "x", "y", "z"]
    gt = pd.DataFrame([(f, 1, 0.0, 0.0, 0.9) for f in range(4)], columns=cols)
    # frames 0-1 id 7, frame 2 nothing predicted, frame 3 id 8: one switch. TrackEval skips
    # a frame without predictions entirely, so the target still counts as tracked there
    # and no fragmentation is counted.
    pred = pd.DataFrame(
        [(0, 7, 0.1, 0, 0.9), (1, 7, 0.2, 0, 0.9), (3, 8, 0.0, 0.3, 0.9)], columns=cols
    )
    r = clear(prepare_sequence(gt, pred, 4))
    assert (r.tp, r.fn, r.fp, r.idsw, r.frag, r.mt, r.pt, r.ml) == (3, 1, 0, 1, 0, 0, 1, 0)
    assert r.mota == pytest.approx((3 - 0 - 1) / 4)
    assert r.motp_m == pytest.approx((0.1 + 0.2 + 0.3) / 3)
    # With a false positive far away in frame 2 that frame is matched (to nothing): the
    # track is interrupted there, so frame 3 starts a fragment.
    fp = pd.DataFrame([(2, 9, 1.5, 1.5, 0.9)], columns=cols)
    r = clear(prepare_sequence(gt, pd.concat([pred, fp]), 4))
    assert (r.tp, r.fn, r.fp, r.idsw, r.frag) == (3, 1, 1, 1, 1)
    far = pd.DataFrame([(0, 7, 0.6, 0, 0.9)], columns=cols)  # beyond 0.5 m: no match
    r = clear(prepare_sequence(gt.iloc[:1], far, 1))
    assert (r.tp, r.fn, r.fp) == (0, 1, 1)


def test_no_predictions_equals_trackeval() -> None:
    gt, _ = _random_sequence(np.random.default_rng(5))
    empty = pd.DataFrame(columns=["frame", "target_id", "x", "y", "z"])
    seq = prepare_sequence(gt, empty, 40)
    _, want = _trackeval(seq)
    got = clear(seq)
    for theirs, ours in FIELDS.items():
        assert getattr(got, ours) == pytest.approx(float(want[theirs]), abs=1e-9), theirs
