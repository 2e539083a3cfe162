"""CLEAR MOT (Bernardin and Stiefelhagen 2008), with TrackEval 1.3.0's exact rules.

Per frame, ground truth and predictions are matched by the Hungarian method
on ``1000 * [continues last frame's match] + similarity``; pairs below the
similarity threshold 0.5 (less float epsilon) cannot match. An identity
switch is a matched ground-truth id whose prediction id differs from the
last one it was matched to (any number of frames before). A frame with no
prediction leaves the "last frame's match" of every id as it was (as
TrackEval does). MT: tracked in more than 80% of its frames, PT: at least
20%, ML: the rest; Frag: times a ground-truth id becomes tracked again after
not being tracked in the previous matched frame, minus one per id.
One corner differs from TrackEval: for a sequence without any ground truth,
TrackEval's per-sequence MOTA and MODA are 0 (it returns before computing
them) while ours are ``-FP`` (what TrackEval's own combination gives).
py-motmetrics keeps earlier correspondences that are still within its
distance threshold before matching the rest, and counts fragmentations its
own way, so its IDSW and Frag may differ (not compared here).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, fields

import numpy as np
from scipy.optimize import linear_sum_assignment

from mhbench.metrics.sequence import SequenceData

__all__ = ["ClearResult", "clear", "clear_matches", "combine_clear"]

THRESHOLD = 0.5
_EPS = np.finfo("float").eps


@dataclass(frozen=True)
class ClearResult:
    """Counts of one sequence (or a sum of sequences) and the scores derived from them."""

    tp: int
    fn: int
    fp: int
    idsw: int
    mt: int
    pt: int
    ml: int
    frag: int
    motp_sum: float
    frames: int
    threshold_m: float

    def _den(self) -> float:
        return max(1.0, self.tp + self.fn)

    @property
    def mota(self) -> float:
        """(TP - FP - IDSW) / (TP + FN)."""
        return (self.tp - self.fp - self.idsw) / self._den()

    @property
    def moda(self) -> float:
        """(TP - FP) / (TP + FN)."""
        return (self.tp - self.fp) / self._den()

    @property
    def motp(self) -> float:
        """Mean similarity of the matches (TrackEval's MOTP)."""
        return self.motp_sum / max(1.0, self.tp)

    @property
    def motp_m(self) -> float:
        """Mean distance of the matches, metres (``2 * threshold * (1 - MOTP)``)."""
        return 2.0 * self.threshold_m * (1.0 - self.motp) if self.tp else float("nan")

    @property
    def recall(self) -> float:
        """TP / (TP + FN)."""
        return self.tp / self._den()

    @property
    def precision(self) -> float:
        """TP / (TP + FP)."""
        return self.tp / max(1.0, self.tp + self.fp)


def _frame_matches(seq: SequenceData) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Per frame, the matched (row indices into ``gt_ids[t]``, column indices into
    ``tracker_ids[t]``) under TrackEval's CLEAR rules (see the module docstring)."""
    none = np.zeros(0, dtype=np.int64)
    prev_frame = np.full(seq.num_gt_ids, np.nan)  # previous frame with predictions
    for g, k, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
        if len(g) == 0 or len(k) == 0:
            yield none, none
            continue
        score = 1000.0 * (k[None, :] == prev_frame[g][:, None]) + sim
        score[sim < THRESHOLD - _EPS] = 0.0
        rows, cols = linear_sum_assignment(-score)
        ok = score[rows, cols] > _EPS
        rows, cols = rows[ok], cols[ok]
        prev_frame[:] = np.nan
        prev_frame[g[rows]] = k[cols]
        yield rows, cols


def clear_matches(seq: SequenceData) -> tuple[np.ndarray, ...]:
    """The CLEAR matching of every frame: ``matches[t]`` (m, 2) int, pairs of (index into
    ``seq.gt_ids[t]``, index into ``seq.tracker_ids[t]``); what the occlusion-recovery and
    lighting metrics read (ids: ``seq.gt_ids[t][matches[t][:, 0]]``)."""
    return tuple(np.stack([rows, cols], axis=1) for rows, cols in _frame_matches(seq))


def clear(seq: SequenceData) -> ClearResult:
    """CLEAR MOT counts of one sequence."""
    n = seq.num_gt_ids
    tp = fn = fp = idsw = 0
    motp_sum = 0.0
    present = np.zeros(n)
    matched = np.zeros(n)
    starts = np.zeros(n)
    last_match = np.full(n, np.nan)  # any frame before: for IDSW
    tracked = np.zeros(n, dtype=bool)  # matched in the previous frame with predictions: Frag
    if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
        return ClearResult(
            0,
            seq.num_gt_dets,
            seq.num_tracker_dets,
            0,
            0,
            0,
            n if seq.num_gt_dets else 0,
            0,
            0.0,
            seq.num_frames,
            seq.threshold_m,
        )
    frames = zip(_frame_matches(seq), seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True)
    for (rows, cols), g, k, sim in frames:
        if len(g) == 0:
            fp += len(k)
            continue
        present[g] += 1
        if len(k) == 0:
            fn += len(g)
            continue
        gm, km = g[rows], k[cols]
        before = last_match[gm]
        idsw += int(np.sum(~np.isnan(before) & (km != before)))
        matched[gm] += 1
        last_match[gm] = km
        starts[gm] += ~tracked[gm]
        tracked[:] = False
        tracked[gm] = True
        tp += len(gm)
        fn += len(g) - len(gm)
        fp += len(k) - len(gm)
        motp_sum += float(np.sum(sim[rows, cols])) if len(gm) else 0.0
    ratio = matched[present > 0] / present[present > 0]
    mt = int(np.sum(ratio > 0.8))
    pt = int(np.sum(ratio >= 0.2)) - mt
    frag = int(np.sum(starts[starts > 0] - 1))
    return ClearResult(
        tp, fn, fp, idsw, mt, pt, n - mt - pt, frag, motp_sum, seq.num_frames, seq.threshold_m
    )


def combine_clear(results: Iterable[ClearResult]) -> ClearResult:
    """Several sequences as one: counts summed, scores recomputed (as TrackEval combines)."""
    items = list(results)
    if not items:
        raise ValueError("no results to combine")
    summed = {
        f.name: sum(getattr(r, f.name) for r in items)
        for f in fields(ClearResult)
        if f.name != "threshold_m"
    }
    return ClearResult(**summed, threshold_m=items[0].threshold_m)
