"""The Gillespie kernels against the plain oracles of tests/naive.py."""

import numba
import numpy as np
import pytest
from scipy import stats

from reduced.chain import gillespie
from reduced.core import _rng
from reduced.core.switching import threshold_counts
from reduced.theory.models import FluxModel, SimplifiedFlux

from .. import naive


def test_rng_matches_python_xoshiro256starstar():
    st = _rng.seed_states(np.random.SeedSequence(7).spawn(1))
    M = (1 << 64) - 1
    rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & M
    s = [int(v) for v in st[0]]
    ref = []
    for _ in range(50):
        ref.append((rotl((s[1] * 5) & M, 7) * 9) & M)
        t = (s[1] << 17) & M
        s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3]; s[2] ^= t
        s[3] = rotl(s[3], 45)
    out = np.empty((1, 50))
    _rng._fill(st.copy(), 0, 0.0, out)
    assert np.array_equal(out[0], np.array([float(r >> 11) for r in ref]))


@pytest.mark.parametrize("lam", [0.7, 6.0, 37.0, 2500.0])
def test_poisson_variates_chi_square(lam):
    st = _rng.seed_states(np.random.SeedSequence(11).spawn(1))
    out = np.empty((1, 200_000))
    _rng._fill(st, 3, lam, out)
    k = out[0].astype(int)
    lo, hi = stats.poisson.ppf([1e-4, 1 - 1e-4], lam).astype(int)
    edges = np.arange(lo, hi + 2)
    obs = np.histogram(np.clip(k, lo, hi), edges)[0]
    p = stats.poisson.pmf(edges[:-1], lam)
    p[0], p[-1] = stats.poisson.cdf(lo, lam), stats.poisson.sf(hi - 1, lam)
    chi2 = ((obs - k.size * p) ** 2 / (k.size * p)).sum()
    assert stats.chi2.sf(chi2, edges.size - 2) > 1e-3


def test_normal_variates_ks_and_tail():
    st = _rng.seed_states(np.random.SeedSequence(12).spawn(1))
    out = np.empty((1, 400_000))
    _rng._fill(st, 2, 0.0, out)
    z = out[0]
    assert stats.kstest(z, "norm").pvalue > 1e-3
    # the tail beyond the ziggurat base r = 3.654 (sampled by the tail method)
    p = 2 * stats.norm.sf(_rng.ZIG_X[1])
    c = np.sum(np.abs(z) > _rng.ZIG_X[1])
    assert abs(c - z.size * p) < 4 * np.sqrt(z.size * p)


def test_ssa_event_by_event_against_python_ssa():
    m = SimplifiedFlux(20, 4.5)
    seed = 3
    res = gillespie.simulate(m, 60.0, 0.05, n_replicas=1, n0=10, rng=seed)
    # the same uniforms the kernel consumed: replica 0's stream
    st = _rng.seed_states([np.random.SeedSequence(seed).spawn(1)[0]])
    u = np.empty((1, int(res.events[0]) + 10))
    _rng._fill(st, 1, 0.0, u)
    samples, times, states = naive.ssa_python(m, 10, u[0], 0.05, res.t.size)
    assert np.array_equal(res.n[0], samples)
    assert len(times) == res.events[0]
    # switching entries at exactly the event times the Python loop reaches the thresholds
    n_lo, n_hi = threshold_counts(20, res.switching.eps_in)
    w, ref_t = 0, []
    for t, n in zip(times, states):
        w2 = 1 if n >= n_hi else (-1 if n <= n_lo else w)
        if w2 != w:
            ref_t.append(t)
        w = w2
    assert len(ref_t) == len(res.switching.t[0]) > 5
    np.testing.assert_allclose(res.switching.t[0], ref_t, rtol=1e-12)


def test_ssa_stationary_histogram_chi_square():
    # 4000 independent replicas from n0 = N/2, each sampled once after ~20 mean
    # residence times (MFPT ~ 4.2 at N=30, mu=4.5), so samples are independent draws
    # from the stationary law; compared with pi from the dense generator.
    m = SimplifiedFlux(30, 4.5)
    res = gillespie.simulate(m, 80.0, 80.0, n_replicas=4000, n0=15, rng=2024)
    n = res.n[:, -1]
    pi = naive.stationary(m)
    obs = np.bincount(n, minlength=31)
    exp = pi * n.size
    keep = exp >= 5  # pool the sparse tails
    o = np.append(obs[keep], obs[~keep].sum())
    e = np.append(exp[keep], exp[~keep].sum())
    chi2 = ((o - e) ** 2 / e).sum()
    assert stats.chi2.sf(chi2, o.size - 1) > 1e-3
    # the test has power: the same samples reject the law of a nearby mu
    e2 = naive.stationary(SimplifiedFlux(30, 4.3)) * n.size
    e2 = np.append(e2[keep], e2[~keep].sum())
    assert stats.chi2.sf(((o - e2) ** 2 / e2).sum(), o.size - 1) < 1e-3


def test_ssa_mfpt_against_exact_chain():
    m = SimplifiedFlux(30, 5.0)
    res = gillespie.simulate(m, 8000.0, 1.0, n_replicas=8, rng=5)
    from reduced.core.switching import mean_first_passage_time, residence_times
    est = mean_first_passage_time(residence_times(res.switching))
    n_lo, n_hi = threshold_counts(30, res.switching.eps_in)
    exact = naive.mfpt(m, n_hi, n_lo)  # from the entry state to the other threshold
    assert est.count > 1500
    assert abs(est.mfpt - exact) < 3 * est.stderr


def test_same_seed_same_result_and_thread_independence():
    m = SimplifiedFlux(40, 4.5)
    kw = dict(n_replicas=6, rng=99)
    a = gillespie.simulate(m, 50.0, 0.5, **kw)
    b = gillespie.simulate(m, 50.0, 0.5, **kw)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        c = gillespie.simulate(m, 50.0, 0.5, **kw)
    finally:
        numba.set_num_threads(old)
    for r in (b, c):
        assert np.array_equal(a.eps, r.eps) and np.array_equal(a.events, r.events)
    d = gillespie.simulate(m, 50.0, 0.5, n_replicas=6, rng=100)
    assert not np.array_equal(a.eps, d.eps)
    # a replica is its own stream: replica 3 is the same in a run of 8 replicas
    e = gillespie.simulate(m, 50.0, 0.5, n_replicas=8, rng=99)
    assert np.array_equal(a.eps, e.eps[:6])


def test_generator_and_seedsequence_inputs():
    m = SimplifiedFlux(20, 5.0)
    g = np.random.default_rng(1)
    a = gillespie.simulate(m, 5.0, 0.5, n_replicas=2, rng=g)
    b = gillespie.simulate(m, 5.0, 0.5, n_replicas=2, rng=g)
    assert not np.array_equal(a.eps, b.eps)  # the generator's stream moves on
    c = gillespie.simulate(m, 5.0, 0.5, n_replicas=2, rng=np.random.default_rng(1))
    assert np.array_equal(a.eps, c.eps)


class _Shifted(FluxModel):
    """SimplifiedFlux with log F lowered by ``drop`` for n >= n_cut: those emissions
    underflow double precision (exp(-1000) = 0.0)."""

    def __init__(self, N, mu, n_cut, drop):
        self.N, self._m, self.n_cut, self.drop = N, SimplifiedFlux(N, mu), n_cut, drop

    def _log_rate(self, n):
        return self._m._log_rate(n) - self.drop * (n >= self.n_cut)


def test_underflowing_rates_are_not_absorbing():
    N = 30
    m = _Shifted(N, 4.5, N - 1, 1000.0)  # F(29), F(30) underflow
    tabs = gillespie.chain_tables(m)
    assert np.all(np.isfinite(tabs.hold)) and np.all(tabs.hold > 0)
    # state N: F(N) e^-1000 out and nothing in: its holding time ~ e^1000 is beyond any
    # run, clamped; state N-1: left emission underflows, right emission F(1) is normal
    assert tabs.hold[N] == 1e300 and tabs.p_up[N - 1] == 1.0 and 0 < tabs.hold[N - 1] < 1e3
    # from N the chain does not move (true holding time ~ e^1000); from N-1 it jumps
    # to N at rate F(1) ~ 1 and stays: finite, and what the chain really does
    res = gillespie.simulate(m, 200.0, 200.0, n_replicas=500, n0=N, rng=1)
    assert np.all(res.n[:, -1] == N) and np.all(res.events == 0)
    res = gillespie.simulate(m, 200.0, 200.0, n_replicas=500, n0=N - 1, rng=1)
    assert np.all(res.n[:, -1] == N) and np.all(res.events == 1)


def test_extreme_mu_long_holding_times():
    # N = 400, mu = 20: the stable state is n = N (all on the left); it is left at rate
    # F(N) = N^2 e^-20 = 3.3e-4 and the chain nearly always comes straight back (rate
    # F(1) ~ 1 against F(N-1) ~ 3.3e-4). Over t_end the number of exits is Poisson with
    # mean F(N) t_end (time spent away is a fraction ~3e-4): events = 2 x exits, within
    # 3 standard deviations.
    m = SimplifiedFlux(400, 20.0)
    t_end = 3e6
    res = gillespie.simulate(m, t_end, t_end / 100, n_replicas=2, n0=400, rng=8)
    assert np.all(res.eps[:, -1] >= 0.49)
    mean = np.exp(m.log_rate(np.array([400.0]))[0]) * t_end
    exits = res.events.sum() / 2
    assert abs(exits - 2 * mean) < 3 * np.sqrt(2 * mean) + 2


@pytest.mark.parametrize("tau_error", [0.02, 0.1])
def test_tau_leap_large_N_variance(tau_error):
    # N = 1e5, mu = 6: the within-well variance against detailed balance in log space.
    # Documented bias: relative +tau_error/2 (an Euler-like step of length
    # tau_error/lambda); the estimate must agree with it within 3 batch-means standard
    # errors plus 0.3% (the bias formula is only the leading order).
    m = SimplifiedFlux(100_000, 6.0)
    lp = naive.stationary_log(m)
    e = np.arange(m.N + 1) / m.N - 0.5
    p = np.exp(lp) * (e > 0)
    p /= p.sum()
    mean = (p * e).sum()
    var = (p * (e - mean) ** 2).sum()
    res = gillespie.simulate(m, 2.0, 1e-4, n_replicas=4, rng=4, method="tau-leap", tau_error=tau_error)
    x = res.eps[:, 100:]  # drop ~10 relaxation times
    assert np.all(res.clipped == 0) and res.leaps.sum() < res.events.sum() / 100
    bm = np.array([b.var() for b in np.array_split(x - mean, 40, axis=1)]) / var
    se = bm.std(ddof=1) / np.sqrt(bm.size)
    assert abs(bm.mean() - (1 + tau_error / 2)) < 3 * se + 0.003
    assert abs(x.mean() - mean) < 0.05 * np.sqrt(var)


def test_validation_messages():
    m = SimplifiedFlux(20, 5.0)
    with pytest.raises(ValueError, match="t_end"):
        gillespie.simulate(m, -1.0, 0.1)
    with pytest.raises(ValueError, match="dt_sample"):
        gillespie.simulate(m, 1.0, 2.0)
    with pytest.raises(ValueError, match="n0"):
        gillespie.simulate(m, 1.0, 0.1, n0=21)
    with pytest.raises(ValueError, match="method"):
        gillespie.simulate(m, 1.0, 0.1, method="exact")
    with pytest.raises(ValueError, match="tau_error"):
        gillespie.simulate(m, 1.0, 0.1, method="tau-leap", tau_error=0.5)
    with pytest.raises(ValueError, match="rng"):
        gillespie.simulate(m, 1.0, 0.1, rng="seed")


def test_extreme_sizes_finite_and_in_the_well():
    # N = 2 (three states) against the dense generator: fraction of time at n = 2
    m = SimplifiedFlux(2, 1.0)
    res = gillespie.simulate(m, 4000.0, 0.1, n_replicas=2, n0=1, rng=6)
    pi = naive.stationary(m)
    b = np.array([x.mean() for x in np.array_split(res.n == 2, 40, axis=1)])
    assert abs(b.mean() - pi[2]) < 3 * b.std(ddof=1) / np.sqrt(b.size)
    # N = 1e6 by tau-leaping: stays at the exact stable state within a few linear-noise
    # standard deviations (~5e-4)
    from reduced.chain.exact.asymptotics import stable_asymmetry
    big = SimplifiedFlux(10**6, 6.0)
    res = gillespie.simulate(big, 2e-3, 2e-5, n_replicas=2, rng=6, method="tau-leap")
    assert np.all(res.clipped == 0) and res.leaps.sum() > 0
    assert np.abs(res.eps[:, 20:] - stable_asymmetry(big)).max() < 5e-3


def test_ssa_with_hydrodynamic_rates_samples_the_exact_chain():
    """The hopping model fed by the hydrodynamic flux (N = 36 discs, slit near the
    transition) against the exact stationary law of the same chain (dense generator)."""
    from reduced import System
    from reduced.chain.exact import mfpt
    from reduced.theory.flux import HydroFlux
    s = System(W=0.16)  # Nbar = 225 as in Fig. 3, with 36 discs
    m = HydroFlux(s, 36, 0.9)
    t_mix = 20 * mfpt(m, 18, 36)  # far beyond the slowest passage from the centre
    res = gillespie.simulate(m, t_mix, t_mix, n_replicas=3000, n0=18, rng=77)
    n = res.n[:, -1]
    pi = naive.stationary(m)
    obs = np.bincount(n, minlength=37)
    exp = pi * n.size
    keep = exp >= 5
    o = np.append(obs[keep], obs[~keep].sum())
    e = np.append(exp[keep], exp[~keep].sum())
    assert stats.chi2.sf(((o - e) ** 2 / e).sum(), o.size - 1) > 1e-3
