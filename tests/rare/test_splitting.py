"""Forward flux sampling (reduced.rare) against independent answers: the chain's
exact birth-death sums (reduced.chain.exact.mfpt), the Fokker-Planck quadrature
(reduced.chain.exact.fp_mfpt), an in-test quadrature of a double well, and direct simulation.
All runs use fixed seeds."""

import math

import numba
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from reduced import rare
from reduced.chain import exact
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.chain.langevin import SDETable
from reduced.theory.models import SimplifiedFlux


def _chain_states(res, N):
    return int(round((res.eps_start + 0.5) * N)), int(round((res.eps_target + 0.5) * N))


# exact log10 MFPT: 3.0, 6.4, 10.2 (seven decades)
@pytest.mark.parametrize("N", [20, 60, 100])
def test_chain_agrees_with_exact_mfpt_over_seven_decades(N):
    m = SimplifiedFlux(N, 6.0)
    r = rare.splitting_mfpt(m, n_trials=1000, n_replicas=16, rng=2024 + N, progress=False)
    nA, nB = _chain_states(r, N)
    assert nA == N - nB and nB == round(N * (0.5 + stable_asymmetry(m)))
    ref = exact.log_mfpt(m, nA, nB)
    assert abs(r.log_mfpt - ref) < 3.0 * r.log_stderr
    assert 0.005 < r.log_stderr < 0.2  # the test has teeth: a few per cent, not 100 %
    assert r.mfpt == pytest.approx(math.exp(r.log_mfpt)) and r.rate == pytest.approx(1.0 / r.mfpt)


def test_chain_far_tail_in_log_space():
    # N = 200, mu = 8: T ~ 1e57, far beyond any simulation; n_trials="auto"
    m = SimplifiedFlux(200, 8.0)
    r = rare.splitting_mfpt(m, n_replicas=8, rng=5, progress=False)
    nA, nB = _chain_states(r, 200)
    ref = exact.log_mfpt(m, nA, nB)
    assert ref / math.log(10) > 55
    assert abs(r.log_mfpt - ref) < 3.0 * r.log_stderr
    assert r.log_stderr < 0.3 and r.log_p < -100
    # the auto rule: predicted per-replica variance of ln P near 0.25
    pred = np.sum((1 - r.p_cond) / r.p_cond) / r.n_trials
    assert 0.15 < pred < 0.4


def test_chain_standard_error_is_honest():
    """z = (T - T_exact) / SE over 40 seeds: unit spread (measured: mean 0.10, sd 1.12).
    With R = 16 replicas the jackknife z is about Student-t with 15 degrees of freedom
    (sd 1.07); with R = 10 the tails are heavier (one z of -5 in 24 seeds), hence 16."""
    N = 40
    m = SimplifiedFlux(N, 6.0)
    dyn = rare.ChainDynamics(m)
    z = []
    for seed in range(40):
        r = rare.splitting_mfpt(dyn, n_trials=600, n_replicas=16, rng=100 + seed, progress=False)
        ref = exact.mfpt(m, *_chain_states(r, N))
        z.append((r.mfpt - ref) / r.stderr)
    z = np.array(z)
    assert abs(z.mean()) < 0.5  # 2.8 sd of the mean of 40
    assert 0.7 < z.std(ddof=1) < 1.4


def test_direct_chain_first_passages_match_exact():
    m = SimplifiedFlux(20, 6.0)
    d = rare.direct_mfpt(m, n_runs=4000, rng=3)
    ref = exact.mfpt(m, 1, 19)
    assert abs(d.mfpt - ref) < 3.0 * d.stderr and d.stderr < 0.03 * ref


@pytest.mark.parametrize("N", [60, 200])  # Fokker-Planck MFPT 1.3e2 and 7.6e5
def test_langevin_agrees_with_fokker_planck(N):
    m = SimplifiedFlux(N, 5.0)
    e = stable_asymmetry(m)
    dyn = rare.LangevinDynamics(m, 1e-3, method="weak2")
    r = rare.splitting_mfpt(dyn, n_trials=1000, n_replicas=20, rng=7, progress=False)
    assert r.eps_start == -e and r.eps_target == e
    ref = exact.log_fp_mfpt(m, -e, e)
    assert abs(r.log_mfpt - ref) < 3.0 * r.log_stderr
    assert r.log_stderr < 0.1


def _double_well(D=0.01, V0=0.06, c=0.25):
    """dx = -V'(x) dt + sqrt(2 D) dW, V = V0 ((x/c)^2 - 1)^2, reflected at +-1/2, and its
    MFPT from -c to c by the double integral, on a fine grid in the test:
    T = (1/D) int_{-c}^{c} e^{V(z)/D} int_{-1/2}^{z} e^{-V(w)/D} dw dz."""
    V = lambda x: V0 * ((x / c) ** 2 - 1.0) ** 2  # noqa: E731
    dV = lambda x: 4.0 * V0 * x * ((x / c) ** 2 - 1.0) / c ** 2  # noqa: E731
    table = SDETable.from_functions(lambda x: -dV(x), lambda x: np.full_like(x, math.sqrt(2 * D)),
                                    n_grid=2**15, source="double well")
    w = np.linspace(-0.5, c, 400_001)
    inner = cumulative_trapezoid(np.exp(-V(w) / D), w, initial=0.0)
    keep = w >= -c
    T = np.trapezoid(np.exp(V(w[keep]) / D) * inner[keep], w[keep]) / D
    return table, c, T


def test_double_well_against_quadrature():
    table, c, T = _double_well()
    assert 1e2 < T < 1e4
    dyn = rare.LangevinDynamics(table, 2e-3, method="weak2")
    r = rare.splitting_mfpt(dyn, -c, c, n_trials=1000, n_replicas=16, rng=11, progress=False)
    assert abs(r.mfpt - T) < 3.0 * r.stderr and r.rel_stderr < 0.1
    # continuous order parameter: the quantile rule gives p_i near p_target
    assert np.all((r.p_cond[:-1] > 0.1) & (r.p_cond[:-1] < 0.4))


def test_double_well_standard_error_is_honest():
    """z against the quadrature over 12 seeds (measured over 20: mean -0.13, sd 0.99);
    the time-step bias at dt = 2e-3 is ~1 %, a fifth of one SE here."""
    table, c, T = _double_well()
    dyn = rare.LangevinDynamics(table, 2e-3, method="weak2")
    z = np.array([(r.mfpt - T) / r.stderr for r in (
        rare.splitting_mfpt(dyn, -c, c, n_trials=300, n_replicas=16, rng=200 + s, progress=False)
        for s in range(12))])
    assert abs(z.mean()) < 0.7  # 2.4 sd of the mean of 12
    assert 0.6 < z.std(ddof=1) < 1.5


@pytest.mark.parametrize("dyn", [rare.ChainDynamics(SimplifiedFlux(30, 6.0)),
                                 rare.LangevinDynamics(SimplifiedFlux(30, 6.0), 2e-3)])
def test_same_seed_same_answer_whatever_the_threads(dyn, monkeypatch):
    m = dyn
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a = rare.splitting_mfpt(m, n_trials=200, n_replicas=3, rng=9, progress=False)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        monkeypatch.setattr(rare.dynamics, "PARALLEL_WORK", 0)  # every batch on the parallel driver
        b = rare.splitting_mfpt(m, n_trials=200, n_replicas=3, rng=9, progress=False)
    finally:
        numba.set_num_threads(old)
    c = rare.splitting_mfpt(m, n_trials=200, n_replicas=3, rng=10, progress=False)
    assert a.log_mfpt == b.log_mfpt and np.array_equal(a.interfaces, b.interfaces)
    assert c.log_mfpt != a.log_mfpt


def test_fixed_interfaces_and_budgets():
    m = SimplifiedFlux(40, 6.0)
    r = rare.splitting_mfpt(m, n_trials=200, n_replicas=4, rng=1, progress=False)
    f = rare.splitting_mfpt(m, n_trials=200, n_replicas=4, interfaces=r.interfaces[:-1],
                                 rng=1, progress=False)
    assert np.array_equal(f.interfaces, r.interfaces) and f.n_pilot == 0
    # replica streams do not depend on whether the pilot ran: same answer
    assert f.log_mfpt == r.log_mfpt
    b = rare.splitting_mfpt(m, n_trials=200, max_trajectories=1, rng=1, progress=False)
    assert b.count == 8  # the minimum before a budget may stop
    e = rare.splitting_mfpt(m, n_trials=200, rel_error=0.08, rng=1, progress=False)
    assert e.rel_stderr <= 0.08 and e.count >= 16


@pytest.mark.parametrize("kw, name", [
    (dict(n_trials=1), "n_trials"), (dict(p_target=1.0), "p_target"), (dict(n_replicas=1), "n_replicas"),
    (dict(eps_start=0.2, eps_target=0.1), "eps_start"), (dict(rel_error=0.0), "rel_error"),
    (dict(cpu_budget=-1.0), "cpu_budget"), (dict(lambda0=0.45), "lambda0"),
    (dict(interfaces=[0.1, -0.1]), "interfaces"), (dict(n_trials="many"), "n_trials")])
def test_bad_input_names_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        rare.splitting_mfpt(SimplifiedFlux(20, 6.0), progress=False, **kw)


def test_monostable_model_needs_states():
    with pytest.raises(ValueError, match="eps_start"):
        rare.splitting_mfpt(SimplifiedFlux(20, 3.0), progress=False)
    with pytest.raises(ValueError, match="method"):
        rare.LangevinDynamics(SimplifiedFlux(20, 6.0), 1e-3, method="rk4")
