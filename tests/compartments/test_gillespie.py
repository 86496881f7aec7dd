"""The SSA on K compartments against independent references: the two-compartment
simulator (K = 2), the exact product-form and lattice laws, conservation of N, the
continuation against the one long run, and hostile inputs."""

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from reduced.chain import gillespie
from reduced.compartments import cluster_fraction_distribution, compartments, lattice_law, stationary_law
from reduced.compartments.gillespie import ChainState, default_start, ramp, simulate
from reduced.theory.models import SimplifiedFlux

from ..hostile import meets_contract


class PairFlux:
    """A receiver-dependent toy flux: F(n_from, n_to) = F_simplified(n_from) (1 + n_to/N)."""

    def __init__(self, N, mu):
        self.base = SimplifiedFlux(N, mu)
        self.N = N

    def log_rate(self, n):
        return self.base.log_rate(n)

    def log_rates(self):
        return self.base.log_rates()

    def log_rate_pair(self, n_from, n_to):
        return self.base.log_rate(n_from) + np.log1p(np.asarray(n_to, dtype=float) / self.N)


def test_two_compartments_are_the_chain():
    m = SimplifiedFlux(200, 6.0)
    ref = gillespie.simulate(m, 300.0, 0.5, n_replicas=3, rng=11, progress=False)
    n0 = ref.n[:, 0]
    run = simulate(compartments(2, m), 300.0, 0.5, n_replicas=3, n0=np.stack([n0, 200 - n0], axis=1), rng=11,
                   progress=False)
    np.testing.assert_array_equal(run.counts[:, :, 0], ref.n)
    np.testing.assert_array_equal(run.counts.sum(axis=2), 200)
    np.testing.assert_array_equal(run.events, ref.events)
    np.testing.assert_array_equal(run.t, ref.t)


@pytest.mark.parametrize("K, ring", [(2, False), (3, False), (4, True)])
def test_split_run_is_the_long_run(K, ring):
    c = compartments(K, SimplifiedFlux(40, 8.0), ring=ring)
    one = simulate(c, 200.0, 0.5, n_replicas=3, rng=4, progress=False)
    a = simulate(c, 70.0, 0.5, n_replicas=3, rng=4, progress=False)
    b = simulate(c, 130.0, 0.5, start=a.final, progress=False)
    np.testing.assert_array_equal(np.concatenate([a.counts, b.counts], axis=1), one.counts)
    np.testing.assert_array_equal(np.concatenate([a.t, b.t]), one.t)
    np.testing.assert_array_equal(a.events + b.events, one.events)


def test_conservation_and_ramp():
    lo, hi = (compartments(3, SimplifiedFlux(60, mu)) for mu in (6.0, 14.0))
    r = ramp([(lo, 50.0), (hi, 50.0), (lo, 50.0)], 1.0, n_replicas=2, rng=1, progress=False)
    assert r.counts.shape == (2, 151, 3) and r.t[-1] == 150.0
    np.testing.assert_array_equal(np.diff(r.t), 1.0)
    np.testing.assert_array_equal(r.counts.sum(axis=2), 60)
    assert r.counts.min() >= 0
    np.testing.assert_array_equal(r.piece[[0, 50, 51, 100, 101, 150]], [0, 0, 1, 1, 2, 2])


def _z_law(run, p_exact, discard):
    """Per-bin z-scores of the time-averaged histogram of the samples of max_k N_k after
    ``discard``, the replicas as independent batches."""
    M = run.counts[:, discard:, :].max(axis=2)
    N = run.N
    per = np.stack([np.bincount(m, minlength=N + 1) / m.size for m in M])
    mean = per.mean(axis=0)
    se = per.std(axis=0, ddof=1) / math.sqrt(per.shape[0])
    keep = p_exact > 0.01
    return (mean[keep] - p_exact[keep]) / np.maximum(se[keep], 1e-12)


@pytest.mark.parametrize("K, ring", [(3, False), (4, True)])
def test_cluster_law_against_product_form(K, ring):
    N = 30
    c = compartments(K, SimplifiedFlux(N, K * K + 0.5), ring=ring)
    frac, p = cluster_fraction_distribution(c)
    p_full = np.zeros(N + 1)
    p_full[np.rint(frac * N).astype(int)] = p
    run = simulate(c, 3000.0, 0.5, n_replicas=24, rng=7, progress=False)
    z = _z_law(run, p_full, discard=200)
    assert np.max(np.abs(z)) < 4.5, z  # 4.5 SE over ~10 bins


def test_marginal_against_product_form_and_histogram_record():
    N, K = 30, 3
    c = compartments(K, SimplifiedFlux(N, 9.5))
    law = stationary_law(c)
    run = simulate(c, 3000.0, 0.5, n_replicas=24, rng=8, progress=False)
    n0 = run.counts[:, 200:, 0]
    per = np.stack([np.bincount(x, minlength=N + 1) / x.size for x in n0])
    z = (per.mean(0) - law.marginals[0]) / np.maximum(per.std(0, ddof=1) / math.sqrt(24), 1e-12)
    assert np.max(np.abs(z[law.marginals[0] > 0.01])) < 4.5
    # the histogram record counts the same samples
    h = simulate(c, 3000.0, 0.5, n_replicas=24, rng=8, record="histogram", progress=False)
    np.testing.assert_array_equal(h.summary.counts, np.stack([np.bincount(m, minlength=N + 1)
                                                              for m in run.counts.max(axis=2)]))


@pytest.mark.parametrize("kind", ["heights", "pair"])
def test_generator_case_against_lattice_law(kind):
    N, K = 24, 3
    if kind == "heights":
        c = compartments(K, [SimplifiedFlux(N, 5.0), SimplifiedFlux(N, 8.0)])
    else:
        c = compartments(K, PairFlux(N, 7.0))
    assert c.case == "generator"
    law = lattice_law(c)
    run = simulate(c, 3000.0, 0.5, n_replicas=24, rng=9, progress=False)
    for k in range(K):
        x = run.counts[:, 200:, k]
        per = np.stack([np.bincount(v, minlength=N + 1) / v.size for v in x])
        z = (per.mean(0) - law.marginals[k]) / np.maximum(per.std(0, ddof=1) / math.sqrt(24), 1e-12)
        assert np.max(np.abs(z[law.marginals[k] > 0.01])) < 4.5, (k, z)


def test_default_start_is_uniform():
    c = compartments(3, SimplifiedFlux(31, 5.0))
    np.testing.assert_array_equal(default_start(c), [11, 10, 10])
    r = simulate(c, 1.0, 1.0, rng=0, progress=False)
    np.testing.assert_array_equal(r.counts[0, 0], [11, 10, 10])
    assert isinstance(r.final, ChainState)


@pytest.mark.parametrize("kwargs", [
    dict(n0=[10, 10, 9]), dict(n0=[10, 10, 10, 0]), dict(n0=[31, -1, 0]), dict(n0=[10.5, 10, 9.5]),
    dict(t_end=-1.0), dict(t_end=math.nan), dict(dt_sample=0.0), dict(dt_sample=5.0), dict(n_replicas=0),
    dict(method="tau"), dict(record="all"), dict(rng=-3), dict(n0=[[10, 10, 10], [30, 0, 0]], n_replicas=3),
])
def test_hostile_arguments(kwargs):
    c = compartments(3, SimplifiedFlux(30, 5.0))
    args = dict(t_end=2.0, dt_sample=1.0, progress=False)
    args.update(kwargs)
    assert meets_contract(lambda: simulate(c, **args), tuple(kwargs)[0]) is None


def test_hostile_geometry_and_start():
    m = SimplifiedFlux(30, 5.0)
    with pytest.raises(ValueError, match="K"):
        compartments(1, m)
    with pytest.raises(ValueError, match="ring"):
        compartments(2, m, ring=True)
    c3 = compartments(3, m)
    a = simulate(c3, 2.0, 1.0, rng=0, progress=False)
    with pytest.raises(ValueError, match="start"):
        simulate(compartments(4, m), 2.0, 1.0, start=a.final, progress=False)
    with pytest.raises(ValueError, match="rng"):
        simulate(c3, 2.0, 1.0, start=a.final, rng=1, progress=False)
    with pytest.raises(ValueError, match="schedule"):
        ramp([], 1.0)
    with pytest.raises(ValueError, match="schedule"):
        ramp([(c3, 2.0), (compartments(4, m), 2.0)], 1.0, progress=False)


def test_interrupt_reaches_python(tmp_path):
    """Ctrl-C during a long run ends it with KeyboardInterrupt within a few seconds."""
    code = textwrap.dedent("""
        import os, signal, threading, time
        from reduced.theory.models import SimplifiedFlux
        from reduced.compartments import compartments
        from reduced.compartments.gillespie import simulate
        c = compartments(5, SimplifiedFlux(1000, 10.0))
        simulate(c, 1.0, 1.0, rng=0, progress=False)  # compile
        threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        t0 = time.perf_counter()
        try:
            simulate(c, 1e7, 1e6, rng=0, progress=False)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t0)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=str(__import__("pathlib").Path(__file__).resolve().parents[2]))
    assert "interrupted" in out.stdout, out.stderr
    assert float(out.stdout.split()[-1]) < 6.0


def test_tau_leap_against_exact_law_at_large_N():
    """K = 3, N = 1e4, mu = 5 (one uniform state): the mean and variance of max_k N_k / N
    by tau-leaping (tau_error = 0.03) against the exact product-form law. Tau-leaping's
    bias of the variance is about +tau_error / 2 (relative; measured +1.7 %), which
    moves the mean by about (E - 1/3) tau_error / 4 = 4e-5; allowed for beside 4.5
    standard errors (16 replicas as batches)."""
    N, te = 10_000, 0.03
    c = compartments(3, SimplifiedFlux(N, 5.0))
    f, p = cluster_fraction_distribution(c)
    mean = float(f @ p)
    var = float(f * f @ p) - mean**2
    run = simulate(c, 2.0, 1e-3, n_replicas=16, rng=5, method="tau-leap", tau_error=te, progress=False)
    assert run.leaps.sum() > 1e6 and run.events.sum() > 10 * run.leaps.sum()  # it leapt, many events a leap
    x = run.cluster[:, 100:]
    m, v = x.mean(axis=1), x.var(axis=1)
    se_m, se_v = m.std(ddof=1) / 4, v.std(ddof=1) / 4
    assert abs(m.mean() - mean) < 4.5 * se_m + (mean - 1 / 3) * te / 4, (m.mean(), mean, se_m)
    assert abs(v.mean() / var - 1) < 4.5 * se_v / var + te / 2 * 1.5, (v.mean() / var, se_v / var)
    np.testing.assert_array_equal(run.counts.sum(axis=2), N)
    assert run.counts.min() >= 0


@pytest.mark.parametrize("K, ring", [(2, False), (3, False), (4, True)])
def test_tau_leap_split_run_is_the_long_run(K, ring):
    N = 3000
    c = compartments(K, SimplifiedFlux(N, 5.0 if K == 2 else K * K + 3.0), ring=ring)
    one = simulate(c, 1.0, 0.01, n_replicas=2, rng=4, method="tau-leap", progress=False)
    a = simulate(c, 0.37, 0.01, n_replicas=2, rng=4, method="tau-leap", progress=False)
    b = simulate(c, 0.63, 0.01, start=a.final, method="tau-leap", progress=False)
    np.testing.assert_array_equal(np.concatenate([a.counts, b.counts], axis=1), one.counts)
    np.testing.assert_array_equal(a.events + b.events, one.events)
    assert one.leaps.sum() > 0
    np.testing.assert_array_equal(one.counts.sum(axis=2), N)


@pytest.mark.parametrize("tau_error", [0.0, 0.3, math.nan, "big"])
def test_tau_leap_hostile_error_parameter(tau_error):
    c = compartments(3, SimplifiedFlux(30, 5.0))
    assert meets_contract(lambda: simulate(c, 2.0, 1.0, method="tau-leap", tau_error=tau_error, progress=False),
                          "tau_error") is None
