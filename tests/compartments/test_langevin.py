"""The Langevin equation on K compartments against independent references: the
two-compartment integrator (K = 2, pathwise on the same increments), the chain's exact
law at large N (diffusion approximation), conservation of N and N_k >= 0, hostile
inputs."""

import math

import numpy as np
import pytest

from reduced.chain import langevin as two
from reduced.compartments import cluster_fraction_distribution, compartments
from reduced.compartments.langevin import simulate, step_limit
from reduced.theory.models import SimplifiedFlux

from ..hostile import meets_contract
from .test_gillespie import PairFlux


@pytest.mark.parametrize("mu, eps0, n_grid, atol", [(6.0, [0.1, -0.2, 0.3], 2**14, 1e-3),
                                                    (14.0, [0.499, -0.499, 0.4991], 2**16, 1e-4)])
def test_two_compartments_are_the_scalar_sde(mu, eps0, n_grid, atol):
    """K = 2: N_0 = n_left = N (1/2 + eps) of reduced.chain.langevin's EM on the same increments
    (dW_0 = -dW: slit 0 carries discs out of compartment 0), reflections included. That
    module interpolates the noise b = sqrt(F_l + F_r) / N linearly, this one F (and takes
    the square root), so the paths differ by the tables' interpolation error, which
    shrinks like n_grid^-2 (measured max |dN_0|: 4e-7 at mu = 6; near the wall at mu = 14,
    1e-4, 8e-6, 3e-7 at n_grid = 2**14, 2**16, 2**18); the drift tables agree to
    rounding."""
    N, dt, n_steps = 400, 1e-3, 2000
    m = SimplifiedFlux(N, mu)
    dW = np.random.default_rng(1).normal(0.0, math.sqrt(dt), (3, n_steps))
    e0 = np.array(eps0)
    ref = two.simulate(m, n_steps * dt, dt, 10 * dt, n_replicas=3, eps0=e0, dW=dW, eps_in=None, n_grid=n_grid,
                       progress=False)
    n0 = np.stack([N * (0.5 + e0), N * (0.5 - e0)], axis=1)
    run = simulate(compartments(2, m), n_steps * dt, dt, 10 * dt, n_replicas=3, n0=n0, dW=-dW[:, :, None],
                   n_grid=n_grid, progress=False)
    assert run.seed is None
    np.testing.assert_allclose(run.counts[:, :, 0], N * (0.5 + ref.eps), rtol=0, atol=atol)
    np.testing.assert_array_equal(run.reflections, ref.reflections)
    if mu == 14.0:  # a cluster pressed against the wall: reflections
        assert run.reflections.sum() > 0


def test_stationary_cluster_fraction_against_exact_law():
    """K = 3, N = 1000, mu = 5 (below the saddle-node: one uniform state). The mean of
    max_k N_k / N against the chain's exact law. Euler-Maruyama's bias is linear in dt
    (measured: +6.1e-4, +2.6e-4, +1.2e-4 at dt = 4e-4, 2e-4, 1e-4) and is removed by
    Richardson extrapolation 2 m(dt) - m(2 dt); the diffusion approximation itself
    differs from the chain by relative O(1/N) of the fluctuations, ~(E[max/N] - 1/3)/N
    = 2e-5, allowed for beside 4.5 standard errors (16 replicas as batches per run)."""
    N = 1000
    c = compartments(3, SimplifiedFlux(N, 5.0))
    f, p = cluster_fraction_distribution(c)
    exact = float(f @ p)
    means, ses = [], []
    for dt, seed in ((1e-4, 3), (2e-4, 4)):
        r = simulate(c, 200.0, dt, 0.02, n_replicas=16, rng=seed, progress=False)
        m = r.cluster[:, 50:].mean(axis=1)
        means.append(m.mean())
        ses.append(m.std(ddof=1) / math.sqrt(m.size))
    extrapolated = 2 * means[0] - means[1]
    se = math.hypot(2 * ses[0], ses[1])
    allowance = (exact - 1 / 3) / N
    assert abs(extrapolated - exact) < 4.5 * se + allowance, (extrapolated, exact, se)
    assert means[1] - means[0] > 0  # the bias is there, and has EM's sign (variance too large)


@pytest.mark.parametrize("K, ring", [(3, False), (4, True), (5, False)])
def test_conservation_and_positivity(K, ring):
    N = 60
    c = compartments(K, SimplifiedFlux(N, 12.0), ring=ring)
    n0 = np.zeros(K)
    n0[0] = N  # every other compartment empty: reflections at N_k = 0 at once
    r = simulate(c, 5.0, 1e-3, 0.01, n_replicas=4, n0=n0, rng=2, progress=False)
    assert r.reflections.sum() > 0
    np.testing.assert_allclose(r.counts.sum(axis=2), N, rtol=1e-12)
    assert r.counts.min() >= 0.0
    assert r.counts.shape == (4, 501, K) and r.t[-1] == pytest.approx(5.0)


def test_seeded_runs_repeat_and_record_their_seed():
    c = compartments(3, SimplifiedFlux(100, 5.0))
    a = simulate(c, 1.0, 1e-3, 0.1, n_replicas=2, rng=9, progress=False)
    b = simulate(c, 1.0, 1e-3, 0.1, n_replicas=2, rng=9, progress=False)
    np.testing.assert_array_equal(a.counts, b.counts)
    assert a.seed.replica(1).spawn_key == (1,)
    one = simulate(c, 1.0, 1e-3, 0.1, n_replicas=1, rng=9, progress=False)
    np.testing.assert_array_equal(one.counts[0], a.counts[0])  # a replica's stream is its own
    assert not np.array_equal(a.counts[0], a.counts[1])


def test_histogram_record_counts_the_samples():
    """record="histogram" on the same stream: the histogram of the cluster fraction is
    np.histogram of the kept samples' max_k N_k / N, its pooled moments are theirs, and
    the run ends in the same compositions; edges given by the user count outliers."""
    from reduced.core.recording import Histogram
    c = compartments(3, SimplifiedFlux(300, 8.0))
    a = simulate(c, 50.0, 1e-4, 0.05, n_replicas=3, rng=4, progress=False)
    h = simulate(c, 50.0, 1e-4, 0.05, n_replicas=3, rng=4, record="histogram", progress=False)
    assert h.counts is None and h.t is None
    edges = h.summary.edges
    assert edges[0] == pytest.approx(1 / 3) and edges[-1] == 1.0
    np.testing.assert_array_equal(h.summary.counts, [np.histogram(x, bins=edges)[0] for x in a.cluster])
    pooled = h.summary.pooled()
    assert pooled["mean"] == pytest.approx(a.cluster.mean(), rel=1e-12)
    assert pooled["var"] == pytest.approx(a.cluster.var(), rel=1e-9)
    np.testing.assert_array_equal(h.final, a.final)
    cut = simulate(c, 50.0, 1e-4, 0.05, n_replicas=3, rng=4, record=Histogram(bins=[0.4, 0.6, 0.8]),
                   progress=False)
    cl = a.cluster
    np.testing.assert_array_equal(cut.summary.below, (cl < 0.4).sum(axis=1))
    np.testing.assert_array_equal(cut.summary.above, (cl > 0.8).sum(axis=1))


@pytest.mark.parametrize("kwargs, name", [
    (dict(n0=[10, 10, 9]), "n0"), (dict(n0=[31, -1, 0]), "n0"), (dict(n0=[10, 10]), "n0"),
    (dict(n0=[10, math.nan, 20]), "n0"), (dict(t_end=-1.0), "t_end"), (dict(t_end=math.inf), "t_end"),
    (dict(dt=0.0), "dt"), (dict(dt=1.0, dt_sample=1.0), "dt"), (dict(dt_sample=0.0105), "dt_sample"),
    (dict(n_replicas=0), "n_replicas"), (dict(method="milstein"), "method"), (dict(rng=-3), "rng"),
    (dict(n_grid=1), "n_grid"), (dict(dW=np.zeros((1, 5, 2))), "dW"), (dict(progress="yes"), "progress"),
    (dict(record="all"), "record"),
])
def test_hostile_arguments(kwargs, name):
    c = compartments(3, SimplifiedFlux(30, 5.0))
    args = dict(t_end=0.1, dt=1e-3, dt_sample=0.01, progress=False)
    args.update(kwargs)
    assert meets_contract(lambda: simulate(c, **args), name) is None


def test_refused_models_and_step_limit():
    with pytest.raises(ValueError, match="compartments"):
        simulate(compartments(3, PairFlux(30, 5.0)), 0.1, 1e-3, 0.01, progress=False)
    with pytest.raises(ValueError, match="compartments"):
        simulate("three boxes", 0.1, 1e-3, 0.01, progress=False)
    c = compartments(3, SimplifiedFlux(30, 5.0))
    lim = step_limit(c)
    g = SimplifiedFlux(30, 5.0)  # the bound by hand: compartment 1 has two slits, each 2 max|F'|
    n = np.linspace(0, 30, 2**14 + 1)
    F = np.exp(g.log_rate(n))
    F[0] = 0.0
    assert lim == pytest.approx(1 / (4 * np.abs(np.diff(F)).max() * 2**14 / 30), rel=1e-12)
    with pytest.raises(ValueError, match="dt"):
        simulate(c, 1.0, 2 * lim, 10 * 2 * lim, progress=False)
