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


def _two_states(centre, spread, n_replicas=2, dwell=50, n_dwell=40):
    """Replicas that switch between +-(centre + d) every ``dwell`` samples, d = +-spread
    in turn: the within-state std is ``spread`` exactly, the std of eps about 0 is
    sqrt(centre^2 + spread^2)."""
    d = spread * np.where(np.arange(dwell * n_dwell) % 2 == 0, 1.0, -1.0)
    sign = np.repeat(np.where(np.arange(n_dwell) % 2 == 0, 1.0, -1.0), dwell)
    return np.array([sign * (centre + d) * (-1) ** r for r in range(n_replicas)])


def test_well_std_is_the_spread_within_a_state_when_the_runs_switch():
    """Issue 24: a run switching between two states gave 0.275 against the within-state
    std 0.077. The two-state series has within-state std 0.077 exactly; 'std' keeps the
    spread over both states, sqrt(0.3^2 + 0.077^2)."""
    x = _two_states(0.3, 0.077)
    est, se = batch_means(x, "well_std", n_batches=10)
    assert est == pytest.approx(0.077, rel=1e-12) and se == pytest.approx(0.0, abs=1e-12)
    # one replica in each state, neither switching: the same
    d = 0.077 * (-1.0) ** np.arange(200)
    steady = np.array([0.3 + d, -0.3 - d])
    assert batch_means(steady, "well_std", n_batches=4)[0] == pytest.approx(0.077, rel=1e-12)
    assert batch_means(x, "std", n_batches=10)[0] == pytest.approx(np.hypot(0.3, 0.077), rel=1e-12)


def test_integrated_time_is_never_a_negative_time():
    """Issue 24: c = 1e300 returned a negative time marked converged. A window can only
    be reached where tau(M) > 0; no window within the runs is a lower bound, >= 0."""
    rng = np.random.default_rng(3)
    x = _ar1(rng, 0.5, (1, 400))
    r = integrated_time(x, c=1e300)
    assert not r.converged and r.tau >= 0.0 and "lower bound" in r.message
    # the largest partial sum: at least the exact tau of the first lag, 1/2 + rho_1 (rho_1 ~ 0.5)
    assert r.tau >= 0.5 + 0.3
    # strictly alternating samples: tau(1) = 1/2 - 1 < 0 would pass any window; now a
    # warning says the window does not resolve tau, and tau > 0
    alt = np.tile([1.0, -1.0], 50) + 1e-3 * rng.standard_normal(100)
    with pytest.warns(RuntimeWarning, match="anticorrelated"):
        r = integrated_time(alt)
    assert r.tau > 0.0


def test_integrated_time_refuses_complex_samples():
    with pytest.raises(ValueError, match="x must hold real numbers, not complex"):
        integrated_time(np.arange(40.0) + 1j)


def test_the_jackknife_needs_two_batches():
    """Issue 24: jackknife_error([1.0]) returned 0.0 from one batch."""
    from reduced.core.estimators import jackknife_error

    for bad in ([1.0], [], 3.0, [[1.0, 2.0]]):
        with pytest.raises(ValueError, match="left_out"):
            jackknife_error(bad)
    with pytest.raises(ValueError, match="left_out must be finite"):
        jackknife_error([1.0, np.nan, 2.0])
    # two batches: sqrt((n - 1) / n * sum of squared deviations) = sqrt(1/2 * 2 * 0.25) = 0.5
    assert jackknife_error([1.0, 2.0]) == pytest.approx(0.5, rel=1e-15)


def test_increment_ratio_of_a_known_path_and_its_refusals():
    """Steps of +1, +1, -1, -1, ...: in four pieces of 41 samples every piece's 40
    increments over one sample are +-1 with mean 0 exactly, variance 1; with nu = 1
    jump per unit time and dt = 1, R(1) = 1 with no spread."""
    from reduced.core.estimators import increment_ratio

    steps = np.tile([1.0, 1.0, -1.0, -1.0], 41)[:163]
    n = np.concatenate([[0.0], np.cumsum(steps)])  # 164 samples
    R, se = increment_ratio([n], [1.0], [1.0], [1], pieces=4)
    assert R[0] == pytest.approx(1.0, rel=1e-12) and se[0] == pytest.approx(0.0, abs=1e-12)
    for kw, name in ((dict(lags=[300]), "paths"), (dict(lags=[0]), "lags"), (dict(pieces=0), "pieces"),
                     (dict(pieces=1), "pieces"), (dict(dt=[0.0]), "dt"), (dict(nu=[1.0, 2.0]), "nu"),
                     (dict(paths=[]), "paths"), (dict(paths=[n[:3]]), "paths")):
        args = {**dict(paths=[n], dt=[1.0], nu=[1.0], lags=[1], pieces=4), **kw}
        with pytest.raises(ValueError, match=name):
            increment_ratio(**args)


def test_slow_dynamics_of_chain_runs_against_the_exact_chain():
    """On SSA runs of a known chain (SimplifiedFlux(30, 5), thresholds n <= 7 and
    n >= 23), fed as a disc run would be (occupations, a sampling interval, the jumps
    per unit time), R(dt) at three lags, tau_int of eps and the MFPT between the
    thresholds each agree with the chain's exact values (exact.increment_variance_ratio,
    exact.integrated_autocorrelation_time, exact.mfpt) within 3 SE (fixed seed)."""
    from reduced.chain import exact, gillespie
    from reduced.core.estimators import slow_dynamics
    from reduced.theory.models import SimplifiedFlux

    m = SimplifiedFlux(30, 5.0)
    t_end, dt = 6000.0, 0.01
    run = gillespie.simulate(m, t_end, dt, n_replicas=8, n0=15, rng=21, progress=False)
    warm = 500  # samples dropped: 5 time units, a third of tau_int, from the symmetric start
    s = slow_dynamics(run.n[:, warm:], dt, run.events / t_end, 30, 7, 23, lag_times=[0.01, 0.1, 1.0])
    ref_R = exact.increment_variance_ratio(m, s.lag_times)
    assert np.all(np.abs(s.R - ref_R) < 3 * s.R_se), (s.R, ref_R, s.R_se)
    assert ref_R[-1] < 0.6  # the lags reach where the drift pulls increments back
    tau = exact.integrated_autocorrelation_time(m, "eps")
    assert s.tau_int_converged and abs(s.tau_int - tau) < 3 * s.tau_int_se, (s.tau_int, tau, s.tau_int_se)
    T = exact.mfpt(m, 23, 7)
    p = s.passage
    assert p.count > 500 and abs(p.mfpt - T) < 3 * p.stderr, (p.mfpt, T, p.stderr, p.count)
    assert np.all(np.diff(p.quantiles) > 0) and p.quantiles[2] < p.mfpt  # a skewed law: the median below the mean
    for kw, name in ((dict(lag_times=[0.015]), "lag_times"), (dict(nu=[1.0, 2.0]), "nu"), (dict(dt=0.0), "dt"),
                     (dict(paths=[[0.0, 31.0]]), "paths"), (dict(lower=23), "lower")):
        args = {**dict(paths=run.n[:, :1000], dt=dt, nu=1.0, N=30, lower=7, upper=23, lag_times=[0.01]), **kw}
        with pytest.raises(ValueError, match=name):
            slow_dynamics(**args)
