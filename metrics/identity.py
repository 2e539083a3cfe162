"""Identity metrics IDF1, IDP, IDR (Ristani et al. 2016), with TrackEval 1.3.0's rules.

One global, one-to-one assignment of ground-truth ids to predicted ids for
the whole sequence, minimising ID false negatives plus ID false positives.
A (ground truth, prediction) pair counts as a potential match in a frame
when their similarity is at least 0.5 (no epsilon here, as in TrackEval).
Unassigned ids pair with a dummy that costs all their detections.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mhbench.metrics.sequence import SequenceData

__all__ = [
    "IdentityResult",
    "combine_identity",
    "global_id_mapping",
    "identity",
    "identity_and_mapping",
]

THRESHOLD = 0.5
_FORBIDDEN = 1e10


@dataclass(frozen=True)
class IdentityResult:
    """ID true positives, false negatives and false positives, and the scores from them."""

    idtp: int
    idfn: int
    idfp: int

    @property
    def idf1(self) -> float:
        """IDTP / (IDTP + (IDFP + IDFN) / 2)."""
        return self.idtp / max(1.0, self.idtp + 0.5 * self.idfp + 0.5 * self.idfn)

    @property
    def idp(self) -> float:
        """IDTP / (IDTP + IDFP)."""
        return self.idtp / max(1.0, self.idtp + self.idfp)

    @property
    def idr(self) -> float:
        """IDTP / (IDTP + IDFN)."""
        return self.idtp / max(1.0, self.idtp + self.idfn)


def _assignment(seq: SequenceData) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The optimal assignment: rows, cols, the FN and FP cost matrices, and the GT detections."""
    ng, nk = seq.num_gt_ids, seq.num_tracker_ids
    together = np.zeros((ng, nk))
    gt_len = np.zeros(ng)
    tr_len = np.zeros(nk)
    for g, k, sim in zip(seq.gt_ids, seq.tracker_ids, seq.similarity, strict=True):
        rows, cols = np.nonzero(sim >= THRESHOLD)
        np.add.at(together, (g[rows], k[cols]), 1)
        gt_len[g] += 1
        tr_len[k] += 1
    # Rows: ground-truth ids, then one dummy per predicted id; columns: predicted
    # ids, then one dummy per ground-truth id.
    fn = np.zeros((ng + nk, nk + ng))
    fp = np.zeros((ng + nk, nk + ng))
    fn[:ng, :nk] = gt_len[:, None] - together
    fn[:ng, nk:] = _FORBIDDEN
    fn[np.arange(ng), nk + np.arange(ng)] = gt_len
    fp[:ng, :nk] = tr_len[None, :] - together
    fp[ng:, :nk] = _FORBIDDEN
    fp[ng + np.arange(nk), np.arange(nk)] = tr_len
    rows, cols = linear_sum_assignment(fn + fp)
    return rows, cols, fn, fp, float(gt_len.sum())


def identity_and_mapping(seq: SequenceData) -> tuple[IdentityResult, dict[int, int]]:
    """Identity counts and the assignment behind them: ground-truth id -> predicted id
    (original ids; ground-truth ids left unassigned are absent). One Hungarian solve."""
    if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
        return IdentityResult(0, seq.num_gt_dets, seq.num_tracker_dets), {}
    rows, cols, fn, fp, n_gt = _assignment(seq)
    idfn = int(fn[rows, cols].sum())
    idfp = int(fp[rows, cols].sum())
    ng, nk = seq.num_gt_ids, seq.num_tracker_ids
    mapping = {
        seq.gt_id_values[r]: seq.tracker_id_values[c]
        for r, c in zip(rows, cols, strict=True)
        if r < ng and c < nk
    }
    return IdentityResult(int(n_gt) - idfn, idfn, idfp), mapping


def identity(seq: SequenceData) -> IdentityResult:
    """Identity counts of one sequence."""
    return identity_and_mapping(seq)[0]


def global_id_mapping(seq: SequenceData) -> dict[int, int]:
    """Ground-truth id -> the predicted id the identity assignment gives it."""
    return identity_and_mapping(seq)[1]


def combine_identity(results: Iterable[IdentityResult]) -> IdentityResult:
    """Several sequences as one: counts summed (as TrackEval combines)."""
    items = list(results)
    return IdentityResult(
        sum(r.idtp for r in items), sum(r.idfn for r in items), sum(r.idfp for r in items)
    )
