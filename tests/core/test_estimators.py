"""The estimators of reduced.core.estimators against processes of known statistics."""

import numpy as np
import pytest

from reduced.core.estimators import batch_means, integrated_time


def test_batch_means_error_is_honest_on_correlated_data():
    """AR(1) with known stationary variance: the batch-means SE of the second moment
    matches the spread of the estimate over independent seeds."""
    phi, n = 0.9, 40_000
    est, ses = [], []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        x = np.empty(n)
        x[0] = rng.normal() / np.sqrt(1 - phi**2)
        noise = rng.normal(size=n)
        for i in range(1, n):
            x[i] = phi * x[i - 1] + noise[i]
        e, s = batch_means(x[None, :] * 0.01, "second_moment", n_batches=20)
        est.append(e)
        ses.append(s)
    est, ses = np.array(est), np.array(ses)
    assert np.mean(est) == pytest.approx(1e-4 / (1 - phi**2), rel=0.02)
    assert np.std(est, ddof=1) / np.mean(ses) == pytest.approx(1.0, abs=0.3)


def test_the_jackknife_of_a_mean_is_its_standard_error():
    """For the sample mean the delete-one jackknife gives exactly s / sqrt(n)."""
    from reduced.core.estimators import jackknife_error

    x = np.random.default_rng(2).standard_normal((25, 3))
    left_out = (x.sum(axis=0) - x) / (len(x) - 1)
    assert np.allclose(jackknife_error(left_out), x.std(axis=0, ddof=1) / np.sqrt(len(x)), rtol=1e-12)


def _ar1(rng, phi, shape):
    """x_k = phi x_{k-1} + w_k started in its stationary law: tau_int = (1 + phi) / (2 (1 - phi))
    samples exactly (1/2 + sum_k phi^k)."""
    w = rng.standard_normal(shape)
    x = np.empty(shape)
    x[:, 0] = w[:, 0] / np.sqrt(1 - phi * phi)
    for k in range(1, shape[1]):
        x[:, k] = phi * x[:, k - 1] + w[:, k]
    return x


def test_integrated_time_against_the_exact_time_of_an_ar1_process():
    rng = np.random.default_rng(7)
    phi, dt = 0.9, 0.5
    exact = dt * (1 + phi) / (2 * (1 - phi))
    est = [integrated_time(_ar1(rng, phi, (2, 4000)), dt=dt) for _ in range(80)]
    tau = np.array([e.tau for e in est])
    assert all(e.converged for e in est)
    # unbiased to within 3 SE of the mean of 80 (the window's truncation costs ~ e^-5)
    assert abs(tau.mean() - exact) < 3 * tau.std(ddof=1) / np.sqrt(tau.size)
    # the Madras-Sokal error is honest (measured 1.2x the spread: slightly conservative)
    ratio = np.mean([e.rel_se * e.tau for e in est]) / tau.std(ddof=1)
    assert 0.9 < ratio < 1.6


def test_integrated_time_flags_runs_too_short_and_refuses_bad_input():
    # two replicas that never leave their states (+1, -1): correlated over the whole run
    rng = np.random.default_rng(8)
    x = np.array([[1.0], [-1.0]]) + 0.01 * rng.standard_normal((2, 200))
    r = integrated_time(x, dt=2.0)
    assert not r.converged and "lower bound" in r.message and r.window == 199
    assert r.tau == pytest.approx(2.0 * 100.0, rel=1e-3)    # 1/2 + sum_{k<200} (1 - k/200)
    with pytest.raises(ValueError, match="all equal"):
        integrated_time(np.ones((2, 100)))
    with pytest.raises(ValueError, match="x"):
        integrated_time([0.0, np.nan] * 20)
    with pytest.raises(ValueError, match="dt"):
        integrated_time(np.arange(40.0), dt=0.0)
    with pytest.raises(ValueError, match="c"):
        integrated_time(np.arange(40.0), c=0.5)
    with pytest.raises(ValueError, match="16"):
        integrated_time(np.arange(10.0))
