"""Bank of SIR particle filters (paper §3, §3.1.4, Eq. 4 and 10), one per target.

State of a particle: ``(x, y, z, vx, vy, vz)``, the box centre (the paper's
state ``s = (x, y, z)``, metres, world frame) and its velocity (m/s), which
the constant white-noise acceleration model needs. A filter step is
predict (`CwnaMotion`, Eq. 4) -> weight (the likelihood, Eq. 5-9) ->
estimate (weighted mean, Eq. 10) -> resample (systematic).

Eq. 4 reads ``s_t = s_{t-1} + ṡ_{t-1} τ + ½ v_t τ²`` with a random
acceleration ``v_t``, held constant over the sampling interval τ; the same
acceleration also moves the velocity, ``ṡ_t = ṡ_{t-1} + v_t τ`` (the
discrete white-noise acceleration model of Bar-Shalom et al., "Estimation
with Applications to Tracking and Navigation", §6.3.3), otherwise the
velocity would never change.

Eq. 10 writes the estimate as ``(1/N) Σ_i w_i s_i``; with weights that sum to
one the ``1/N`` would shrink the estimate towards the origin, so the sound
reading, used here, is the weighted mean ``Σ_i w_i s_i`` with ``Σ_i w_i = 1``.

For real-time operation the paper keeps a global particle set shared evenly
among the targets' filters: `ParticleBank` gives each of T targets
``budget // T`` particles (at least 1) and re-splits when targets come and go,
resampling every filter to its new size so no filter's distribution changes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mhbench.errors import MhbenchError, UserInputError

__all__ = [
    "STATE_DIM",
    "CwnaMotion",
    "ExponentialSmoother",
    "ParticleBank",
    "effective_sample_size",
    "systematic_resample",
    "weighted_mean",
]

STATE_DIM = 6
"""Particle state length: ``(x, y, z, vx, vy, vz)``."""


def _vector3(value: ArrayLike, what: str) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    if not np.all(np.isfinite(a)) or np.any(a < 0.0):
        raise UserInputError(f"{what}: expected 3 finite numbers >= 0, got {a.tolist()}")
    return a


@dataclass(frozen=True)
class CwnaMotion:
    """Constant white-noise acceleration motion (Eq. 4).

    ``accel_std``: (3,) standard deviation of the random acceleration along
    world x, y, z, m/s² (a scalar applies to all three). The default,
    5 m/s² in x and y, let filters follow the turns of ``paper-five-targets``
    better than 2 m/s² (frames 100-139, 320x240, colour cue with a
    foreground mask, 100 particles a target, filters started on the ground
    truth: mean error 0.18 against 0.21 m; 10 m/s² gave 0.18); z noise 0 keeps the
    box centre's height constant, as a walking person's is.
    """

    accel_std: tuple[float, float, float] | float = (5.0, 5.0, 0.0)

    def __post_init__(self) -> None:
        _vector3(self.accel_std, "accel_std")

    def propagate(self, states: np.ndarray, dt: float, rng: np.random.Generator) -> np.ndarray:
        """States (..., 6) one interval ``dt`` (s) later, each with its own random acceleration."""
        sigma = _vector3(self.accel_std, "accel_std")
        if not dt > 0.0:
            raise MhbenchError(f"CwnaMotion: dt must be > 0 s, got {dt}")
        a = rng.standard_normal((*states.shape[:-1], 3)) * sigma
        out = np.empty_like(states)
        out[..., :3] = states[..., :3] + states[..., 3:] * dt + 0.5 * a * dt * dt
        out[..., 3:] = states[..., 3:] + a * dt
        return out


def systematic_resample(
    weights: np.ndarray, rng: np.random.Generator, n_out: int | None = None
) -> np.ndarray:
    """Indices (..., n_out) drawn by systematic resampling from weights (..., n), one row each.

    One uniform offset ``u ~ U[0, 1)`` per row; sample ``k`` picks the
    particle whose cumulative weight interval holds ``(u + k) / n_out``, so
    particle ``i`` is picked ``floor(n_out w_i)`` or ``ceil(n_out w_i)``
    times (weights normalised per row). ``n_out`` defaults to ``n``.
    Indices come out sorted within a row.
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim == 0 or w.shape[-1] == 0:
        raise MhbenchError(f"systematic_resample: expected weights (..., n >= 1), got {w.shape}")
    if np.any(~np.isfinite(w)) or np.any(w < 0.0):
        raise MhbenchError("systematic_resample: weights must be finite and >= 0")
    n = w.shape[-1]
    n_out = n if n_out is None else int(n_out)
    rows = w.reshape(-1, n)
    total = rows.sum(axis=1, keepdims=True)
    if np.any(total <= 0.0):
        raise MhbenchError("systematic_resample: every row needs a positive weight sum")
    cdf = np.cumsum(rows / total, axis=1)
    cdf[:, -1] = 1.0
    offset = np.arange(len(rows), dtype=np.float64)[:, None]
    u = (rng.random((len(rows), 1)) + np.arange(n_out)) / n_out
    # one searchsorted over all rows: row r's cdf and positions are shifted into (r, r + 1]
    flat = np.searchsorted((cdf + offset).ravel(), (u + offset).ravel(), side="right")
    idx = np.minimum(flat.reshape(len(rows), n_out) - (offset * n).astype(np.intp), n - 1)
    return idx.reshape((*w.shape[:-1], n_out))


def effective_sample_size(weights: np.ndarray) -> np.ndarray:
    """``1 / Σ w_i²`` of normalised weights (..., n) -> (...), between 1 and n."""
    w = weights / weights.sum(axis=-1, keepdims=True)
    return 1.0 / np.square(w).sum(axis=-1)


def weighted_mean(states: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 10, the estimate ``Σ_i w_i s_i`` (..., d) of states (..., n, d), weights (..., n).

    Weights are normalised per filter (see the module docstring on ``1/N``).
    """
    w = weights / weights.sum(axis=-1, keepdims=True)
    return np.einsum("...n,...nd->...d", w, states)


class ParticleBank:
    """SIR particle filters of every target, sharing a global particle budget evenly.

    ``budget``: total particles; each of T targets gets ``max(1, budget //
    T)``. ``motion``: the prediction model. ``resample_ess``: resample a
    filter when its effective sample size falls below this fraction of its
    particle count (1.0, the default, resamples at every step: the paper's
    SIR filter; lower values resample less often).

    ``ids``: target ids in filter order; ``states``: (T, n, 6);
    ``weights``: (T, n), normalised per filter.
    """

    def __init__(
        self, budget: int, motion: CwnaMotion | None = None, *, resample_ess: float = 1.0
    ) -> None:
        if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
            raise UserInputError(f"particle budget: expected an int >= 1, got {budget!r}")
        if not 0.0 <= resample_ess <= 1.0:
            raise UserInputError(f"resample_ess: expected a number in [0, 1], got {resample_ess!r}")
        self.budget = budget
        self.motion = motion or CwnaMotion()
        self.resample_ess = resample_ess
        self.ids: list[int] = []
        self.states = np.zeros((0, budget, STATE_DIM))
        self.weights = np.zeros((0, budget))

    @property
    def n_particles(self) -> int:
        """Particles per filter now (the budget's share for the current targets)."""
        return self.states.shape[1]

    def share(self, n_targets: int) -> int:
        """Particles per filter for ``n_targets`` targets: ``max(1, budget // n_targets)``."""
        return max(1, self.budget // max(1, n_targets))

    def add(
        self,
        target_id: int,
        position: ArrayLike,
        rng: np.random.Generator,
        *,
        velocity: ArrayLike = (0.0, 0.0, 0.0),
        position_std: ArrayLike = (0.1, 0.1, 0.0),
        velocity_std: ArrayLike = (0.3, 0.3, 0.0),
    ) -> None:
        """Start a filter for a new target around ``position`` (3,) m and ``velocity`` (3,) m/s.

        Its particles are Gaussian around them (standard deviations in m and
        m/s); every filter is re-split to the new share of the budget.
        """
        if target_id in self.ids:
            raise MhbenchError(f"ParticleBank: target {target_id} already has a filter")
        n = self.share(len(self.ids) + 1)
        self._resize(n, rng)
        mean = np.concatenate([_finite3(position, "position"), _finite3(velocity, "velocity")])
        std = np.concatenate(
            [_vector3(position_std, "position_std"), _vector3(velocity_std, "velocity_std")]
        )
        new = mean + rng.standard_normal((n, STATE_DIM)) * std
        self.ids.append(int(target_id))
        self.states = np.concatenate([self.states, new[None]], axis=0)
        self.weights = np.concatenate([self.weights, np.full((1, n), 1.0 / n)], axis=0)

    def remove(self, target_id: int, rng: np.random.Generator) -> None:
        """Drop a target's filter; the others grow to the new share of the budget."""
        if target_id not in self.ids:
            raise MhbenchError(f"ParticleBank: no filter for target {target_id}")
        k = self.ids.index(target_id)
        del self.ids[k]
        self.states = np.delete(self.states, k, axis=0)
        self.weights = np.delete(self.weights, k, axis=0)
        self._resize(self.share(len(self.ids)), rng)

    def _resize(self, n: int, rng: np.random.Generator) -> None:
        if not self.ids:
            self.states = np.zeros((0, n, STATE_DIM))
            self.weights = np.zeros((0, n))
        elif n != self.n_particles:
            idx = systematic_resample(self.weights, rng, n)
            self.states = np.take_along_axis(self.states, idx[..., None], axis=1)
            self.weights = np.full((len(self.ids), n), 1.0 / n)

    def predict(self, dt: float, rng: np.random.Generator) -> None:
        """Move every particle one interval ``dt`` (s) with the motion model (Eq. 4)."""
        if self.ids:
            self.states = self.motion.propagate(self.states, dt, rng)

    def update(self, log_likelihood: np.ndarray) -> None:
        """Multiply the weights by the likelihood, given as its log (T, n).

        A filter whose likelihoods are all ``-inf`` or NaN (no information)
        keeps its weights.
        """
        ll = np.asarray(log_likelihood, dtype=np.float64)
        if ll.shape != self.weights.shape:
            raise MhbenchError(
                f"ParticleBank.update: expected log-likelihoods of shape {self.weights.shape}, "
                f"got {ll.shape}"
            )
        ll = np.where(np.isnan(ll), -np.inf, ll)
        peak = ll.max(axis=1, keepdims=True)
        informative = np.isfinite(peak[:, 0])
        with np.errstate(invalid="ignore"):
            w = self.weights * np.exp(ll - np.where(np.isfinite(peak), peak, 0.0))
        total = w.sum(axis=1, keepdims=True)
        ok = informative & (total[:, 0] > 0.0)
        self.weights = np.where(ok[:, None], w / np.where(total > 0.0, total, 1.0), self.weights)

    def estimate(self) -> np.ndarray:
        """Eq. 10 per filter: weighted mean state (T, 6)."""
        return weighted_mean(self.states, self.weights)

    def resample(self, rng: np.random.Generator) -> np.ndarray:
        """Systematic resampling of the filters whose effective sample size is low.

        Returns the (T,) bool mask of the filters that were resampled.
        """
        if not self.ids:
            return np.zeros(0, dtype=bool)
        n = self.n_particles
        due = effective_sample_size(self.weights) < self.resample_ess * n - 1e-9
        due |= self.resample_ess >= 1.0
        if due.any():
            idx = systematic_resample(self.weights[due], rng)
            self.states[due] = np.take_along_axis(self.states[due], idx[..., None], axis=1)
            self.weights[due] = 1.0 / n
        return due


def _finite3(value: ArrayLike, what: str) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    if not np.all(np.isfinite(a)):
        raise MhbenchError(f"{what}: expected 3 finite numbers, got {a.tolist()}")
    return a


class ExponentialSmoother:
    """Exponential smoothing of each target's output position (§3.1.4, "to reduce the jitter").

    ``alpha`` in (0, 1]: ``y_t = alpha x_t + (1 - alpha) y_{t-1}`` per
    target id; 1 switches smoothing off. A target's first value passes
    through unchanged.
    """

    def __init__(self, alpha: float = 1.0) -> None:
        if not 0.0 < alpha <= 1.0:
            raise UserInputError(f"smoothing alpha: expected a number in (0, 1], got {alpha!r}")
        self.alpha = alpha
        self._last: dict[int, np.ndarray] = {}

    def __call__(self, ids: Sequence[int], values: np.ndarray) -> np.ndarray:
        """Smoothed values (T, d) of ``values`` (T, d) of targets ``ids`` (T,)."""
        out = np.array(values, dtype=np.float64, copy=True)
        for k, tid in enumerate(ids):
            prev = self._last.get(int(tid))
            if prev is not None:
                out[k] = self.alpha * out[k] + (1.0 - self.alpha) * prev
            self._last[int(tid)] = out[k].copy()
        return out

    def forget(self, ids: Iterable[int]) -> None:
        """Drop the memory of these targets (lost or removed)."""
        for tid in ids:
            self._last.pop(int(tid), None)
