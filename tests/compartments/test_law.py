"""The exact stationary law of K compartments, against independent references: brute-force
enumeration of the compositions, the null vector of a dense generator built from the
hopping rule (tests/naive_compartments.py), the two-compartment birth-death law of
reduced.chain.exact, a plain O(N^2) log-space convolution written here, and the balance
pi Q = 0 with the sparse generator."""

import math

import numpy as np
import pytest
from scipy.special import logsumexp

from reduced.chain import exact
from reduced.compartments import (
    cluster_fraction_distribution,
    cluster_law,
    compartments,
    generator,
    lattice_law,
    stationary_law,
    time_stationary_law,
)
from reduced.compartments.lattice import CompositionLattice, lattice_log_pi
from reduced.theory.models import SimplifiedFlux, TabulatedFlux

from .. import naive_compartments as naive


def _brute_marginals(comps, p, K, N):
    marg = np.zeros((K, N + 1))
    mx = np.zeros(N + 1)
    for c, q in zip(comps, p):
        for k in range(K):
            marg[k, c[k]] += q
        mx[max(c)] += q
    return marg, mx


@pytest.mark.parametrize("K", [2, 3, 4, 5])
@pytest.mark.parametrize("N,mu", [(1, 3.0), (6, 0.5), (9, 8.0), (12, 30.0)])
def test_product_law_against_enumeration(K, N, mu):
    m = SimplifiedFlux(N, mu)
    comps, p, lZ = naive.product_law(m, K)
    marg, mx = _brute_marginals(comps, p, K, N)
    law = stationary_law(compartments(K, m))
    assert law.case == "product"
    assert law.log_Z - law.tilt * N == pytest.approx(lZ, rel=1e-13, abs=1e-12)
    np.testing.assert_allclose(law.marginals, marg, rtol=1e-12, atol=1e-15)
    cl = cluster_law(compartments(K, m))
    full = np.zeros(N + 1)
    full[cl.M] = cl.p
    np.testing.assert_allclose(full, mx, rtol=1e-12, atol=1e-15)
    for c, q in list(zip(comps, p))[:: max(1, len(comps) // 7)]:
        assert law.log_probability(np.array(c)) == pytest.approx(math.log(q), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("ring", [False, True])
def test_product_law_is_the_generators_null_vector(ring):
    # the derivation (detailed balance slit by slit) against linear algebra, row and ring
    K, N, m = 4, 7, SimplifiedFlux(7, 9.0)
    comps, Q = naive.dense_generator([m] * K, K, ring, N)
    pi = naive.null_vector(Q)
    law = stationary_law(compartments(K, m, ring=ring))
    mine = np.array([math.exp(law.log_probability(np.array(c))) for c in comps])
    np.testing.assert_allclose(mine, pi, rtol=1e-9, atol=1e-15)


def test_constant_slit_factors_keep_the_product_form():
    # F_s = c_s F: still a zero-range process with the same law (c_s cancel slit by slit)
    N, K = 8, 3
    m = SimplifiedFlux(N, 7.0)
    n = np.arange(1, N + 1, dtype=float)
    scaled = TabulatedFlux(N, n, 5.0 * np.exp(m.log_rate(n)))
    comp = compartments(K, [m, scaled])
    assert comp.case == "product"
    np.testing.assert_allclose(comp.weights, [1.0, 5.0], rtol=1e-12)
    comps, Q = naive.dense_generator([m, scaled], K, False, N)
    pi = naive.null_vector(Q)
    law = stationary_law(comp)
    mine = np.array([math.exp(law.log_probability(np.array(c))) for c in comps])
    np.testing.assert_allclose(mine, pi, rtol=1e-9, atol=1e-15)


def test_two_compartments_reproduce_the_birth_death_law():
    for N, mu in [(50, 3.0), (400, 6.0), (3000, 4.2)]:
        m = SimplifiedFlux(N, mu)
        law = stationary_law(compartments(2, m))
        ref = exact.log_stationary_distribution(m)
        np.testing.assert_allclose(law.log_marginals[0], ref, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(law.log_marginals[1], ref[::-1], rtol=1e-12, atol=1e-9)
        f, p = cluster_fraction_distribution(m, 2)
        pi = np.exp(ref)
        M = np.round(f * N).astype(int)
        expect = np.where(2 * M == N, pi[M], pi[M] + pi[N - M])
        np.testing.assert_allclose(p, expect, rtol=1e-10, atol=1e-300)


def _plain_log_convolve(a, b):
    n = np.arange(a.size)
    return np.array([logsumexp(a[: k + 1] + b[k::-1]) for k in n])


@pytest.mark.parametrize("K,mu", [(3, 2.0), (5, 12.0), (5, 40.0)])
def test_large_N_marginals_against_plain_convolution(K, mu):
    # the block-skipping kernel against every pair summed, at N = 1500 (uniform and clustered)
    N = 1500
    m = SimplifiedFlux(N, mu)
    lF = m.log_rate(np.arange(N + 1.0))
    lw = np.concatenate([[0.0], -np.cumsum(lF[1:])])
    Z = lw.copy()
    for _ in range(K - 2):
        Z = _plain_log_convolve(Z, lw)
    lm = lw + Z[::-1]
    lm -= logsumexp(lm)
    law = stationary_law(compartments(K, m))
    keep = lm > -700
    np.testing.assert_allclose(law.log_marginals[0][keep], lm[keep], rtol=1e-10, atol=1e-8)


def test_cluster_law_at_large_N_sums_to_one_and_matches_the_marginals_above_half():
    N = 4000
    for K, mu in [(3, 8.0), (5, 8.6), (5, 30.0)]:
        comp = compartments(K, SimplifiedFlux(N, mu))
        cl = cluster_law(comp)
        law = stationary_law(comp)
        assert np.exp(logsumexp(cl.log_p)) == pytest.approx(1.0, abs=1e-12)
        hi = cl.M > N / 2  # at most one compartment holds more than half
        np.testing.assert_allclose(cl.log_p[hi], math.log(K) + law.log_marginals[0, cl.M[hi]], rtol=1e-12)
        assert cl.M[0] == math.ceil(N / K)


def test_row_and_ring_share_the_product_law():
    m = SimplifiedFlux(40, 12.0)
    a = stationary_law(compartments(4, m))
    b = stationary_law(compartments(4, m, ring=True))
    np.testing.assert_array_equal(a.log_marginals, b.log_marginals)
    # and every compartment has the same marginal (exchangeable)
    assert np.ptp(a.log_marginals, axis=0).max() == 0.0


def test_sparse_generator_balances_the_product_law():
    comp = compartments(3, SimplifiedFlux(60, 9.0), ring=True)
    Q, lat = generator(comp)
    lp, _, _ = lattice_log_pi(comp, lat)
    pi = np.exp(lp - lp.max())
    flux_in = Q.T @ pi  # (pi Q)_b, zero in balance
    scale = pi * np.abs(Q.diagonal())
    keep = scale > 1e-250
    assert np.max(np.abs(flux_in[keep]) / scale[keep]) < 1e-12
    np.testing.assert_allclose(np.asarray(Q.sum(axis=1)).ravel(), 0.0, atol=1e-9)


# ---------------------------------------------------------------- broken product form

def _heights_models(N):
    return [SimplifiedFlux(N, 6.0), SimplifiedFlux(N, 9.0)]


@pytest.mark.parametrize("case", ["pair", "heights", "pair-ring"])
def test_generator_law_against_dense_null_vector(case):
    N, K = 10, 3
    if case == "heights":
        models, ring = _heights_models(N), False
    else:
        ring = case == "pair-ring"
        models = [naive.CoupledFlux(N, 7.0, 3.0)] * (K if ring else K - 1)
    comp = compartments(K, models, ring=ring)
    assert comp.case == "generator"
    comps, Q = naive.dense_generator(models, K, ring, N)
    pi = naive.null_vector(Q)
    law = stationary_law(comp)
    assert law.case == "generator" and law.residual < 1e-12
    mine = np.array([math.exp(law.log_probability(np.array(c))) for c in comps])
    np.testing.assert_allclose(mine, pi, rtol=1e-9, atol=1e-14)
    # and it is not the product law of any one of the slit fluxes
    prod = stationary_law(compartments(K, SimplifiedFlux(N, 7.0)))
    assert np.max(np.abs(law.marginals - prod.marginals)) > 1e-3


def test_pair_model_with_two_compartments_is_the_birth_death_law():
    m = naive.CoupledFlux(80, 6.0, 2.0)
    law = stationary_law(compartments(2, m))
    assert law.case == "generator"
    np.testing.assert_allclose(law.log_marginals[0], exact.log_stationary_distribution(m), rtol=1e-11, atol=1e-10)


def test_gth_keeps_the_far_well_of_a_metastable_chain():
    # K = 3, N = 300, mu = 8: the wells are ~1e-40 apart in probability; the lattice law
    # (GTH) must still equal the product law in every state that double can hold
    comp = compartments(3, SimplifiedFlux(300, 8.0))
    a = stationary_law(comp)
    b = lattice_law(comp)
    assert b.case == "generator" and b.residual < 1e-11
    keep = a.log_marginals > -600
    np.testing.assert_allclose(b.log_marginals[keep], a.log_marginals[keep], rtol=1e-11, atol=1e-10)


def test_generator_cluster_law_against_enumeration():
    N, K = 9, 3
    models = _heights_models(N)
    comps, Q = naive.dense_generator(models, K, False, N)
    pi = naive.null_vector(Q)
    _, mx = _brute_marginals(comps, pi, K, N)
    f, p = cluster_fraction_distribution(compartments(K, models))
    np.testing.assert_allclose(p, mx[np.round(f * N).astype(int)], rtol=1e-9, atol=1e-14)


def test_lattice_rank_is_a_bijection():
    lat = CompositionLattice(4, 9)
    assert lat.size == math.comb(12, 3)
    assert sorted(map(tuple, lat.states)) == sorted(naive.compositions(9, 4))
    np.testing.assert_array_equal(lat.index(lat.states), np.arange(lat.size))


def test_time_stationary_law_reports_times():
    out = time_stationary_law(K=3, N=200, repeat=2)
    assert out["law_seconds"] > 0 and out["cluster_seconds"] > 0 and out["N"] == 200


@pytest.mark.parametrize("K,mu", [(3, 5.0), (4, 12.0), (5, 20.0)])
def test_cluster_law_below_half_against_truncated_convolution(K, mu):
    # P(max <= M) = [z^N] (sum_{n<=M} w(n) z^n)^K / Z, by plain convolutions, at N = 600
    N = 600
    m = SimplifiedFlux(N, mu)
    lF = m.log_rate(np.arange(N + 1.0))
    lw = np.concatenate([[0.0], -np.cumsum(lF[1:])])

    def log_count(M):
        t = np.where(np.arange(N + 1) <= M, lw, -np.inf)
        Z = t.copy()
        for _ in range(K - 1):
            Z = np.array([logsumexp(Z[: k + 1] + t[k::-1]) for k in range(N + 1)])
        return Z[N]

    cl = cluster_law(compartments(K, m))
    cdf = np.logaddexp.accumulate(cl.log_p)
    for M in np.linspace(math.ceil(N / K) + 2, N // 2, 4).astype(int):
        expect = log_count(M) - log_count(N)
        assert cdf[M - cl.M[0]] == pytest.approx(expect, rel=1e-10, abs=1e-10)


def _recursion_steps(K, N):
    """The inner steps of the recursion over the truncation level, counted by walking
    its loops (``_convolve.max_law_dp``): at level M, p terms for each n of each power p."""
    steps, m0 = 0, -(-N // K) - 1
    for M in range(m0 + 1, N // 2):
        for p in range(2, K):
            steps += p * max(0, N - (K - p) * (M + 1) - M + 1)
    return steps


@pytest.mark.parametrize("K", [2, 3, 4, 6])
@pytest.mark.parametrize("N", [1, 7, 60, 301])
def test_the_cluster_laws_work_estimate_covers_its_recursion(K, N):
    """The estimate checked against the work limit holds the law's convolutions at worst
    ((K - 1) (N + 1)^2 / 2), the truncated powers at worst, and the recursion's steps
    exactly (to the K per level)."""
    from reduced.compartments.law import cluster_work, law_work

    assert law_work(K, N) == 0.5 * (K - 1) * (N + 1) ** 2
    extra = cluster_work(K, N) - law_work(K, N) - _recursion_steps(K, N)
    assert 0 <= extra <= K * K * (N / K + 1) ** 2 / 2 + K * N


def test_a_law_beyond_hours_or_beyond_double_precision_is_refused_at_once(monkeypatch):
    """Issue 24: at N = 1e7 the cluster law ran for hours; at mu = 1e300 it raised
    FloatingPointError / ZeroDivisionError. Both are refused before any convolution: the
    work (against $SANDDEMON_MAX_WORK) and the size of the log weights (log P would be
    rounded by more than 1e-3)."""
    from reduced.compartments.law import cluster_work

    monkeypatch.delenv("SANDDEMON_MAX_WORK", raising=False)
    big = compartments(3, SimplifiedFlux(10**7, 9.0))
    assert cluster_work(3, 10**7) > 1e14  # ~12 h at the measured 3e9 steps/s
    with pytest.raises(ValueError, match="N = 10000000 discs in K = 3") as err:
        cluster_law(big)  # the default budget of an exact law, EXACT_WORK, refuses it
    assert "gillespie" in str(err.value)  # what to do instead
    monkeypatch.setenv("SANDDEMON_MAX_WORK", "1e14")
    with pytest.raises(ValueError, match="more than the 1e\\+14"):
        cluster_law(big)  # a limit the user sets replaces the default
    with pytest.raises(ValueError, match="compartments: the flux model's log weights"):
        cluster_law(compartments(3, SimplifiedFlux(30, 1e300)))
    with pytest.raises(ValueError, match="model"):
        cluster_fraction_distribution(SimplifiedFlux(30, 1e300), 3)
    # a steep but resolved flux: every disc in one compartment, as enumeration says
    m = SimplifiedFlux(9, 1e4)
    comps, p, _ = naive.product_law(m, 3)
    full = np.zeros(10)
    full[cluster_law(compartments(3, m)).M] = cluster_law(compartments(3, m)).p
    np.testing.assert_allclose(full, _brute_marginals(comps, p, 3, 9)[1], rtol=1e-12, atol=1e-15)
