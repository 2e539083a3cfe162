"""The reference tracker's track table: one row per tracked target, in order of birth.

The particle bank (`particle_filter.ParticleBank`) holds each target's
filter; `TrackTable` holds it with the rest of the target's state, as
columns of one length T, and is the only place rows are added and removed,
so the columns stay in step with the bank's ids.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .particle_filter import ExponentialSmoother, ParticleBank

__all__ = ["TrackTable"]


@dataclass
class TrackTable:
    """The tracked targets, T rows, for C cameras and appearance vectors of length L.

    Columns: ``reference`` (T, C, L) float, the reference appearance per view
    (§3.1.3); ``valid`` (T, C) bool, whether that reference exists;
    ``misses`` (T,) int, frames without a supporting detection; ``blind``
    (T,) int, frames with the scan suspended (§4.3) since the last matched
    detection; ``score`` (T,) float, the last matched detection's score;
    ``lost`` (T,) bool, both cues unusable this frame (§4.4); ``person`` (T,)
    float, the running mean of the person verifier's decisions, and ``looks``
    (T,) int, how many it has (`verifier`). ``bank``: the
    filters, one per row (``bank.ids``); ``smoother``: the output smoothing
    (Eq. 10), which forgets a removed target.
    """

    bank: ParticleBank
    smoother: ExponentialSmoother
    n_cameras: int
    length: int
    reference: np.ndarray = field(init=False)
    valid: np.ndarray = field(init=False)
    misses: np.ndarray = field(init=False)
    blind: np.ndarray = field(init=False)
    score: np.ndarray = field(init=False)
    lost: np.ndarray = field(init=False)
    person: np.ndarray = field(init=False)
    looks: np.ndarray = field(init=False)

    _COLUMNS = ("reference", "valid", "misses", "blind", "score", "lost", "person", "looks")

    def __post_init__(self) -> None:
        self.reference = np.zeros((0, self.n_cameras, self.length))
        self.valid = np.zeros((0, self.n_cameras), dtype=bool)
        self.misses = np.zeros(0, dtype=np.int64)
        self.blind = np.zeros(0, dtype=np.int64)
        self.score = np.zeros(0)
        self.lost = np.zeros(0, dtype=bool)
        self.person = np.zeros(0)
        self.looks = np.zeros(0, dtype=np.int64)

    def __len__(self) -> int:
        return len(self.bank.ids)

    @property
    def ids(self) -> list[int]:
        """The targets' ids, one per row."""
        return self.bank.ids

    def add(self, target_id: int, centre: Any, rng: np.random.Generator) -> None:
        """A new last row: a filter around ``centre`` (x, y, z) metres, no reference, no
        misses, not lost."""
        self.bank.add(target_id, centre, rng)
        new: dict[str, np.ndarray] = {
            "reference": np.zeros((1, self.n_cameras, self.length)),
            "valid": np.zeros((1, self.n_cameras), dtype=bool),
            "misses": np.zeros(1, dtype=np.int64),
            "blind": np.zeros(1, dtype=np.int64),
            "score": np.zeros(1),
            "lost": np.zeros(1, dtype=bool),
            "person": np.zeros(1),
            "looks": np.zeros(1, dtype=np.int64),
        }
        for name in self._COLUMNS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))

    def remove(self, k: int, rng: np.random.Generator) -> None:
        """Row ``k`` goes: its filter (its particles are shared out anew), its smoothing
        state and every column's row."""
        target_id = self.bank.ids[k]
        self.bank.remove(target_id, rng)
        self.smoother.forget([target_id])
        for name in self._COLUMNS:
            setattr(self, name, np.delete(getattr(self, name), k, axis=0))
