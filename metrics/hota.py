"""HOTA (Luiten et al. 2021) with its DetA, AssA and LocA, with TrackEval 1.3.0's rules.

A global alignment score between every ground-truth and predicted id (their
soft overlap over the sequence) weighs the per-frame Hungarian matching;
each localisation threshold alpha in 0.05, 0.10, ..., 0.95 then keeps the
matches whose similarity reaches it (less float epsilon). Scores per alpha
are arrays of 19; the summary values are their means.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mhbench.metrics.sequence import SequenceData

__all__ = ["ALPHAS", "HotaResult", "combine_hota", "hota"]

ALPHAS = np.arange(0.05, 0.99, 0.05)
"""Localisation thresholds (similarity), as in TrackEval."""
_EPS = np.finfo("float").eps


@dataclass(frozen=True, eq=False)
class HotaResult:
    """Per-alpha arrays (19,): detection counts, association and localisation accuracy."""

    tp: np.ndarray
    fn: np.ndarray
    fp: np.ndarray
    ass_a: np.ndarray
    ass_re: np.ndarray
    ass_pr: np.ndarray
    loc_a: np.ndarray

    @property
    def det_a(self) -> np.ndarray:
        """TP / (TP + FN + FP) per alpha."""
        return self.tp / np.maximum(1, self.tp + self.fn + self.fp)

    @property
    def det_re(self) -> np.ndarray:
        """TP / (TP + FN) per alpha."""
        return self.tp / np.maximum(1, self.tp + self.fn)

    @property
    def det_pr(self) -> np.ndarray:
        """TP / (TP + FP) per alpha."""
        return self.tp / np.maximum(1, self.tp + self.fp)

    @property
    def hota_alpha(self) -> np.ndarray:
        """sqrt(DetA * AssA) per alpha."""
        return np.sqrt(self.det_a * self.ass_a)

    @property
    def owta_alpha(self) -> np.ndarray:
        """sqrt(DetRe * AssA) per alpha."""
        return np.sqrt(self.det_re * self.ass_a)

    @property
    def hota(self) -> float:
        """HOTA, the mean over alpha."""
        return float(np.mean(self.hota_alpha))


def _empty(tp_fn_fp: tuple[float, float, float]) -> HotaResult:
    n = len(ALPHAS)
    tp, fn, fp = (np.full(n, float(v)) for v in tp_fn_fp)
    zero = np.zeros(n)
    return HotaResult(tp, fn, fp, zero, zero.copy(), zero.copy(), np.ones(n))


def hota(seq: SequenceData) -> HotaResult:
    """HOTA arrays of one sequence."""
    if seq.num_tracker_dets == 0:
        return _empty((0, seq.num_gt_dets, 0))
    if seq.num_gt_dets == 0:
        return _empty((0, 0, seq.num_tracker_dets))
    ng, nk = seq.num_gt_ids, seq.num_tracker_ids
    overlap = np.zeros((ng, nk))
    gt_len = np.zeros((ng, 1))
    tr_len = np.zeros((1, nk))
    for g, k, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
        denom = sim.sum(0)[None, :] + sim.sum(1)[:, None] - sim
        soft = np.zeros_like(sim)
        ok = denom > _EPS
        soft[ok] = sim[ok] / denom[ok]
        overlap[g[:, None], k[None, :]] += soft
        gt_len[g] += 1
        tr_len[0, k] += 1
    alignment = overlap / (gt_len + tr_len - overlap)
    n = len(ALPHAS)
    tp, fn, fp, loc = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    pairs = np.zeros((n, ng, nk))
    for g, k, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
        if len(g) == 0:
            fp += len(k)
            continue
        if len(k) == 0:
            fn += len(g)
            continue
        rows, cols = linear_sum_assignment(-(alignment[g[:, None], k[None, :]] * sim))
        matched_sim = sim[rows, cols]
        for a, alpha in enumerate(ALPHAS):
            keep = matched_sim >= alpha - _EPS
            m = int(keep.sum())
            tp[a] += m
            fn[a] += len(g) - m
            fp[a] += len(k) - m
            if m:
                loc[a] += matched_sim[keep].sum()
                pairs[a][g[rows[keep]], k[cols[keep]]] += 1
    ass_a, ass_re, ass_pr = np.zeros(n), np.zeros(n), np.zeros(n)
    for a in range(n):
        c = pairs[a]
        weight = np.maximum(1, tp[a])
        ass_a[a] = np.sum(c * (c / np.maximum(1, gt_len + tr_len - c))) / weight
        ass_re[a] = np.sum(c * (c / np.maximum(1, gt_len))) / weight
        ass_pr[a] = np.sum(c * (c / np.maximum(1, tr_len))) / weight
    loc_a = np.maximum(1e-10, loc) / np.maximum(1e-10, tp)
    return HotaResult(tp, fn, fp, ass_a, ass_re, ass_pr, loc_a)


def combine_hota(results: Iterable[HotaResult]) -> HotaResult:
    """Several sequences as one: counts summed, association and localisation
    averaged with the true positives as weights (as TrackEval combines)."""
    items = list(results)
    tp = sum(r.tp for r in items)
    weight = np.maximum(1.0, tp)

    def weighted(name: str) -> np.ndarray:
        return sum(getattr(r, name) * r.tp for r in items) / weight

    loc = np.maximum(1e-10, sum(r.loc_a * r.tp for r in items)) / np.maximum(1e-10, tp)
    return HotaResult(
        tp,
        sum(r.fn for r in items),
        sum(r.fp for r in items),
        weighted("ass_a"),
        weighted("ass_re"),
        weighted("ass_pr"),
        loc,
    )
