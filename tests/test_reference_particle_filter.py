"""Reference tracker, particle-filter bank (§3.1.4, Eq. 4 and 10)."""

from __future__ import annotations

import numpy as np
import pytest

from mhbench.errors import MhbenchError, UserInputError
from mhbench.trackers.reference.particle_filter import (
    CwnaMotion,
    ExponentialSmoother,
    ParticleBank,
    effective_sample_size,
    systematic_resample,
    weighted_mean,
)


@pytest.mark.parametrize("seed", range(5))
def test_systematic_counts_of_dyadic_weights_are_exact(seed):
    w = np.array([0.5, 0.25, 0.125, 0.0, 0.125])
    idx = systematic_resample(w, np.random.default_rng(seed))
    # n w = [2.5, 1.25, 0.625, 0, 0.625]: each count is the floor or the ceiling
    counts = np.bincount(idx, minlength=5)
    assert counts.sum() == 5 and counts[3] == 0
    assert np.all(counts >= np.floor(5 * w)) and np.all(counts <= np.ceil(5 * w))
    idx8 = systematic_resample(w, np.random.default_rng(seed), n_out=8)
    assert np.bincount(idx8, minlength=5).tolist() == [4, 2, 1, 0, 1]  # 8 w is integral


def test_systematic_counts_bound_random_weights_row_by_row():
    rng = np.random.default_rng(3)
    w = rng.random((6, 40)) ** 3
    w[2, :] = 0.0
    w[2, 17] = 1.0  # one particle holds everything
    idx = systematic_resample(w, rng, n_out=25)
    assert idx.shape == (6, 25)
    for row, weights in zip(idx, w, strict=True):
        counts = np.bincount(row, minlength=40)
        expected = 25 * weights / weights.sum()
        assert np.all(counts >= np.floor(expected) - 1e-9)
        assert np.all(counts <= np.ceil(expected) + 1e-9)
        assert np.all(np.diff(row) >= 0)
    assert set(idx[2].tolist()) == {17}


def test_systematic_rejects_bad_weights():
    rng = np.random.default_rng(0)
    with pytest.raises(MhbenchError, match="positive weight sum"):
        systematic_resample(np.zeros(4), rng)
    with pytest.raises(MhbenchError, match="finite"):
        systematic_resample(np.array([0.5, np.nan]), rng)


def test_weighted_mean_and_ess():
    states = np.array([[[0.0, 0.0], [2.0, 4.0]]])
    np.testing.assert_allclose(weighted_mean(states, np.array([[3.0, 1.0]])), [[0.5, 1.0]])
    np.testing.assert_allclose(effective_sample_size(np.array([1.0, 1.0, 1.0, 1.0])), 4.0)
    np.testing.assert_allclose(effective_sample_size(np.array([1.0, 0.0, 0.0])), 1.0)


def test_cwna_without_noise_is_constant_velocity():
    s = np.array([[1.0, 2.0, 0.9, 0.5, -1.0, 0.0]])
    out = CwnaMotion(accel_std=0.0).propagate(s, 0.1, np.random.default_rng(0))
    np.testing.assert_allclose(out, [[1.05, 1.9, 0.9, 0.5, -1.0, 0.0]])


def test_cwna_noise_has_the_model_covariance():
    dt, sigma = 0.2, 3.0
    s = np.zeros((200_000, 6))
    out = CwnaMotion(accel_std=(sigma, sigma, 0.0)).propagate(s, dt, np.random.default_rng(1))
    # position noise 1/2 a dt^2, velocity noise a dt, perfectly correlated
    np.testing.assert_allclose(out[:, 0].std(), 0.5 * sigma * dt * dt, rtol=0.01)
    np.testing.assert_allclose(out[:, 3].std(), sigma * dt, rtol=0.01)
    np.testing.assert_allclose(np.corrcoef(out[:, 1], out[:, 4])[0, 1], 1.0, atol=1e-9)
    assert np.all(out[:, 2] == 0.0) and np.all(out[:, 5] == 0.0)
    with pytest.raises(MhbenchError, match="dt"):
        CwnaMotion().propagate(s[:1], 0.0, np.random.default_rng(0))


def test_budget_is_shared_evenly_as_targets_come_and_go():
    rng = np.random.default_rng(0)
    bank = ParticleBank(300)
    bank.add(7, (0.0, 0.0, 0.9), rng)
    assert bank.n_particles == 300 and bank.states.shape == (1, 300, 6)
    bank.add(3, (1.0, 0.0, 0.9), rng)
    bank.add(5, (2.0, 0.0, 0.9), rng)
    assert bank.ids == [7, 3, 5] and bank.states.shape == (3, 100, 6)
    bank.add(9, (3.0, 0.0, 0.9), rng)
    assert bank.n_particles == 75
    np.testing.assert_allclose(bank.weights.sum(axis=1), 1.0)
    before = bank.estimate()
    bank.remove(3, rng)
    assert bank.ids == [7, 5, 9] and bank.n_particles == 100
    # the surviving filters keep their distributions (resampled, means nearly unchanged)
    np.testing.assert_allclose(bank.estimate()[:, :2], before[[0, 2, 3], :2], atol=0.05)
    assert bank.share(7) == 42 and ParticleBank(3).share(5) == 1
    with pytest.raises(MhbenchError, match="already has a filter"):
        bank.add(7, (0.0, 0.0, 0.9), rng)
    with pytest.raises(MhbenchError, match="no filter for target 3"):
        bank.remove(3, rng)


def test_filter_converges_to_the_likelihood_peak():
    rng = np.random.default_rng(42)
    truth = np.array([1.3, -0.7, 0.9])
    bank = ParticleBank(1000, CwnaMotion((1.0, 1.0, 0.0)))
    bank.add(1, (0.9, -0.3, 0.9), rng, position_std=(0.4, 0.4, 0.0))
    for _ in range(25):
        bank.predict(1 / 15, rng)
        d2 = np.square(bank.states[..., :3] - truth).sum(axis=-1)
        bank.update(-d2 / (2 * 0.05**2))  # a Gaussian likelihood, 5 cm wide
        est = bank.estimate()
        bank.resample(rng)
    np.testing.assert_allclose(est[0, :3], truth, atol=0.02)
    assert np.linalg.norm(est[0, 3:]) < 0.5  # velocity settles near zero


def test_update_without_information_keeps_weights():
    rng = np.random.default_rng(0)
    bank = ParticleBank(10)
    bank.add(1, (0.0, 0.0, 0.0), rng)
    bank.add(2, (0.0, 0.0, 0.0), rng)
    ll = np.zeros((2, 5))
    ll[0, :] = -np.inf
    ll[1, :] = [0.0, np.log(3.0), -np.inf, np.nan, 0.0]
    bank.update(ll)
    np.testing.assert_allclose(bank.weights[0], 0.2)
    np.testing.assert_allclose(bank.weights[1], [0.2, 0.6, 0.0, 0.0, 0.2])
    with pytest.raises(MhbenchError, match="expected log-likelihoods"):
        bank.update(np.zeros((2, 4)))


def test_resampling_threshold():
    rng = np.random.default_rng(0)
    lazy = ParticleBank(100, resample_ess=0.5)
    lazy.add(1, (0.0, 0.0, 0.0), rng)
    lazy.add(2, (0.0, 0.0, 0.0), rng)
    w = np.zeros((2, 50))
    w[1, :5] = 10.0  # filter 2 collapses onto 5 particles; filter 1 stays uniform
    lazy.update(w)
    assert lazy.resample(rng).tolist() == [False, True]
    np.testing.assert_allclose(lazy.weights, 1 / 50)
    always = ParticleBank(10)
    always.add(1, (0.0, 0.0, 0.0), rng)
    assert always.resample(rng).tolist() == [True]


def test_same_seed_same_particles():
    def run(seed):
        rng = np.random.default_rng(seed)
        bank = ParticleBank(60)
        bank.add(1, (0.0, 0.0, 0.9), rng)
        bank.add(2, (1.0, 0.0, 0.9), rng)
        for _ in range(3):
            bank.predict(0.1, rng)
            bank.update(-np.square(bank.states[..., 0]))
            bank.resample(rng)
        return bank.states

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_exponential_smoother():
    sm = ExponentialSmoother(0.25)
    np.testing.assert_allclose(sm([1, 2], np.array([[0.0], [8.0]])), [[0.0], [8.0]])
    np.testing.assert_allclose(sm([2, 1], np.array([[0.0], [4.0]])), [[6.0], [1.0]])
    sm.forget([2])
    np.testing.assert_allclose(sm([2], np.array([[1.0]])), [[1.0]])
    np.testing.assert_allclose(ExponentialSmoother(1.0)([1], np.array([[3.0]])), [[3.0]])
    with pytest.raises(UserInputError, match="smoothing alpha"):
        ExponentialSmoother(0.0)


def test_parameters_are_validated():
    with pytest.raises(UserInputError, match="particle budget"):
        ParticleBank(0)
    with pytest.raises(UserInputError, match="resample_ess"):
        ParticleBank(10, resample_ess=2.0)
    with pytest.raises(UserInputError, match="accel_std"):
        CwnaMotion(accel_std=(-1.0, 0.0, 0.0))
