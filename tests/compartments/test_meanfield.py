"""Mean-field theory of K compartments against independent references: the flow written
per compartment (tests/naive_compartments.py), finite differences, the conservation of N
along an ODE solution, closed forms (uniform instability at mu = K^2, the inertia count
of unstable directions), saddle-nodes recomputed here by two other formulations, and the
two-compartment bifurcation of reduced.theory.bifurcation."""

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from reduced import System
from reduced.compartments import (
    Geometry,
    bifurcation_h,
    bifurcation_mu,
    compartments,
    eigenvalues,
    flow,
    jacobian,
    saddle_node_mu,
    stationary_states,
)
from reduced.compartments.meanfield import arrangements
from reduced.theory.bifurcation import bifurcation_diagram
from reduced.theory.flux import flux_table
from reduced.theory.models import FluxModel, SimplifiedFlux

from .. import naive_compartments as naive


def _models(kind, N, n_slits):
    if kind == "simplified":
        return [SimplifiedFlux(N, 7.0)] * n_slits
    if kind == "pair":
        return [naive.CoupledFlux(N, 7.0, 2.5)] * n_slits
    return [SimplifiedFlux(N, 5.0 + s) for s in range(n_slits)]  # differently shaped slits


@pytest.mark.parametrize("kind", ["simplified", "pair", "heights"])
@pytest.mark.parametrize("ring", [False, True])
def test_flow_matches_the_per_compartment_formula_and_conserves_N(kind, ring):
    K, N = 4, 200
    g = Geometry(K, ring)
    models = _models(kind, N, g.n_slits)
    comp = compartments(K, models, ring=ring)
    rng = np.random.default_rng(3)
    n = rng.dirichlet(np.ones(K)) * N
    np.testing.assert_allclose(flow(comp, n), naive.flow(models, K, ring, n), rtol=1e-12, atol=1e-9)

    def rhs(t, y):
        y = np.clip(y, 0.0, N) * N / np.clip(y, 0.0, N).sum()
        return flow(comp, y)

    sol = solve_ivp(rhs, (0.0, 2.0), n, rtol=1e-10, atol=1e-10)
    assert sol.success
    np.testing.assert_allclose(sol.y.sum(axis=0), N, rtol=1e-9)


@pytest.mark.parametrize("kind", ["simplified", "pair"])
def test_jacobian_against_finite_differences_of_the_naive_flow(kind):
    K, N, ring = 3, 100, True
    models = _models(kind, N, 3)
    comp = compartments(K, models, ring=ring)
    n = np.array([55.0, 30.0, 15.0])
    J = jacobian(comp, n)
    h = 1e-4
    ref = np.empty((K, K))
    for l in range(K):
        e = np.zeros(K)
        e[l] = h
        ref[:, l] = (naive.flow(models, K, ring, n + e) - naive.flow(models, K, ring, n - e)) / (2 * h)
    np.testing.assert_allclose(J, ref, rtol=1e-6, atol=1e-6 * np.abs(ref).max())
    np.testing.assert_allclose(J.sum(axis=0), 0.0, atol=1e-9 * np.abs(J).max())


@pytest.mark.parametrize("K,ring", [(K, ring) for K in range(2, 7) for ring in (False, True) if K >= 3 or not ring])
def test_uniform_state_loses_stability_at_mu_K_squared(K, ring):
    mu_c = K * K
    b = bifurcation_mu(K, [mu_c * (1 - 1e-6), mu_c * (1 + 1e-6)], ring=ring)
    uni = b.states[b.states.peaks == 0]
    assert list(uni.stable) == [True, False]
    assert b.uniform_instability == mu_c
    # and in the model's units, from the numerical Jacobian
    N = 1000
    for mu, stable in ((mu_c * 0.999, True), (mu_c * 1.001, False)):
        ev = eigenvalues(compartments(K, SimplifiedFlux(N, mu), ring=ring), np.full(K, N / K))
        assert (ev.max() < 0) == stable


def _g_prime(x, mu):
    return 2 * x * (1 - mu * x * x) * np.exp(-mu * x * x)


@pytest.mark.parametrize("K,ring", [(3, False), (4, True), (5, False)])
def test_states_are_stationary_and_their_eigenvalues_match_the_numerical_jacobian(K, ring):
    N = 1000
    mus = [0.8 * K * K, 1.2 * K * K]
    b = bifurcation_mu(K, mus, ring=ring)
    assert (b.states.peaks > 0).any()
    for _, row in b.states.iterrows():
        model = SimplifiedFlux(N, row.mu)
        comp = compartments(K, model, ring=ring)
        n = N * np.array([row[f"x{k}"] for k in range(K)])
        scale = N * N * math.exp(float(model.log_rate(np.array([N / K]))[0]) - 2 * math.log(N))
        assert np.max(np.abs(naive.flow([model] * comp.n_slits, K, ring, n))) < 1e-9 * max(1.0, scale) * N
        ev = eigenvalues(comp, n) / N  # model units -> reduced (tau = N F0 t)
        np.testing.assert_allclose(np.sort(ev), np.sort(row.eigenvalues), rtol=1e-6,
                                   atol=1e-7 * max(1.0, np.abs(row.eigenvalues).max()))


def test_unstable_directions_follow_the_inertia_count():
    # Sylvester: j - 1 + [j/d_hi + (K-j)/d_lo > 0] unstable directions, any arrangement
    for K, ring in ((4, False), (5, True), (6, False)):
        b = bifurcation_mu(K, np.linspace(0.3, 1.6, 9) * K * K, ring=ring)
        rows = b.states[b.states.peaks > 0]
        assert len(rows) > 20
        for _, r in rows.iterrows():
            dh, dl = _g_prime(r.x_hi, r.mu), _g_prime(r.x_lo, r.mu)
            expect = r.peaks - 1 + int(r.peaks / dh + (K - r.peaks) / dl > 0)
            assert r.unstable_directions == expect


def test_saddle_node_mu_of_two_compartments_is_the_pitchfork():
    assert saddle_node_mu(2) == 4.0
    assert bifurcation_mu(2, [5.0]).saddle_nodes.empty


def _one_peaked_exists(K, mu):
    """Independent: does log g(a) = log g((1-a)/(K-1)) have a root a in (1/K, 1)?"""
    def h(a):
        b = (1 - a) / (K - 1)
        return 2 * np.log(a / b) - mu * (a * a - b * b)
    a = np.linspace(1 / K + 1e-6, 1 - 1e-9, 20001)
    i = int(np.argmin(h(a)))
    res = minimize_scalar(h, bounds=(a[max(i - 1, 0)], a[min(i + 1, a.size - 1)]), method="bounded",
                          options={"xatol": 1e-13})
    return min(h(a).min(), res.fun) < 0


@pytest.mark.parametrize("K", [3, 4, 5])
def test_saddle_node_against_a_bisection_on_existence(K):
    lo, hi = 4.0, K * K - 1e-3
    assert not _one_peaked_exists(K, lo) and _one_peaked_exists(K, hi)
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _one_peaked_exists(K, mid) else (mid, hi)
    assert saddle_node_mu(K) == pytest.approx(0.5 * (lo + hi), abs=1e-9)


@pytest.mark.parametrize("K", [3, 5])
def test_saddle_node_against_the_jacobian_determinant_on_the_branch(K):
    # along the one-peaked branch (parametrised by x_hi, mu from the balance), the
    # Jacobian of the naive flow on sum dN = 0 is singular at the fold
    N, ring = 1, False

    def mu_of(a):
        b = (1 - a) / (K - 1)
        return 2 * math.log(a / b) / (a * a - b * b)

    def det(a):
        b = (1 - a) / (K - 1)
        mu = mu_of(a)
        x = np.array([a] + [b] * (K - 1))
        g = lambda y: y * y * math.exp(-mu * y * y)  # noqa: E731
        d = 1e-6
        J = np.empty((K, K))
        for l in range(K):
            e = np.zeros(K)
            e[l] = d
            f = lambda z: np.array([sum(g(z[j]) - g(z[k]) for j in (k - 1, k + 1) if 0 <= j < K)  # noqa: E731
                                    for k in range(K)])
            J[:, l] = (f(x + e) - f(x - e)) / (2 * d)
        Q = np.linalg.qr(np.eye(K)[:, :K - 1] - 1.0 / K)[0]
        return np.linalg.det(Q.T @ J @ Q)

    a = np.linspace(1 / K + 0.01, 0.99, 300)
    s = np.sign([det(v) for v in a])
    i = np.nonzero(s[:-1] != s[1:])[0]
    assert i.size == 1
    a_star = brentq(det, a[i[0]], a[i[0] + 1], xtol=1e-12)
    assert saddle_node_mu(K) == pytest.approx(mu_of(a_star), rel=1e-7)


def test_multi_peaked_saddle_node_against_a_scan():
    K, j = 5, 2
    b = bifurcation_mu(K, [23.0])
    row = b.saddle_nodes[b.saddle_nodes.peaks == 2].iloc[0]

    def mu_of(a):
        lo = (1 - j * a) / (K - j)
        return 2 * math.log(a / lo) / (a * a - lo * lo)

    a = np.linspace(1 / K + 1e-4, 1 / j - 1e-6, 100001)
    k = int(np.argmin([mu_of(v) for v in a]))
    res = minimize_scalar(mu_of, bounds=(a[k - 1], a[k + 1]), method="bounded", options={"xatol": 1e-12})
    assert row.mu == pytest.approx(res.fun, rel=1e-12)
    assert row.x_hi == pytest.approx(res.x, abs=1e-6)
    assert (row.unstable_outer, row.unstable_inner) == (1, 2)
    assert b.saddle_nodes.mu.min() == pytest.approx(saddle_node_mu(K), rel=1e-15)


def test_one_peaked_states_are_born_at_the_saddle_node_and_coexist_with_the_uniform_one():
    K = 4
    mu_sn = saddle_node_mu(K)
    b = bifurcation_mu(K, [mu_sn * (1 - 1e-7), mu_sn * (1 + 1e-7), 0.5 * (mu_sn + K * K)])
    one = b.states[b.states.peaks == 1]
    assert not (one.mu < mu_sn).any()
    above = one[one.mu > mu_sn]
    assert above.stable.any() and (~above.stable).any()  # a stable and an unstable partner
    uni = b.states[(b.states.peaks == 0) & (b.states.mu > mu_sn)]
    assert uni.stable.all()  # hysteresis: the uniform state is still stable


def test_two_compartments_match_the_simplified_pitchfork():
    s = System()
    nbar = 225.0
    hs = np.linspace(0.3, 2.0, 12)
    ref = bifurcation_diagram(s, nbar, hs, theory="simplified")
    b = bifurcation_mu(2, [s.mu(h, nbar) for h in hs])
    asym = b.states[b.states.peaks == 1].sort_values("mu")
    r = ref[ref.eps > 0].sort_values("mu")
    np.testing.assert_allclose(asym.x0.to_numpy() - 0.5, r.eps.to_numpy(), rtol=1e-12)
    np.testing.assert_array_equal(asym.stable.to_numpy(), r.stable.to_numpy())
    uni = b.states[b.states.peaks == 0].sort_values("mu")
    np.testing.assert_array_equal(uni.stable.to_numpy(), ref[ref.eps == 0].sort_values("mu").stable.to_numpy())


def _simplified_log_flux(s, nbar, N):
    def lf(n, h):
        mu = 4 * np.pi * s.g * np.asarray(h) * s.r ** 2 * (1 - s.e) ** 2 * nbar ** 2 / s.v_b ** 2
        with np.errstate(divide="ignore"):
            return 2 * np.log(np.asarray(n, dtype=float)) - mu * (np.asarray(n, dtype=float) / N) ** 2
    return lf


@pytest.mark.parametrize("K", [3, 4])
def test_h_diagram_of_the_simplified_flux_is_the_mu_diagram(K):
    s, N = System(), 360
    nbar = N / s.W
    hs = np.array([0.4, 0.8, 1.3, 2.0])
    bh = bifurcation_h(K, _simplified_log_flux(s, nbar, N), N, hs, h_range=(0.1, 3.0))
    bm = bifurcation_mu(K, [s.mu(h, nbar) for h in hs])
    cols = [f"x{k}" for k in range(K)]
    keep = bm.states.x_lo < (1 - 2e-4) / K  # the h route stops 1e-4 short of the uniform state
    keep |= bm.states.peaks == 0
    np.testing.assert_allclose(bh.states[cols].to_numpy(), bm.states[keep][cols].to_numpy(), atol=1e-9)
    np.testing.assert_array_equal(bh.states.stable.to_numpy(), bm.states[keep].stable.to_numpy())
    sn = bifurcation_mu(K, [1.0]).saddle_nodes
    assert len(bh.saddle_nodes) == len(sn)
    np.testing.assert_allclose([s.mu(h, nbar) for h in bh.saddle_nodes.h], sn.mu, rtol=1e-10)
    assert bh.uniform_instability == pytest.approx(s.h_critical_simplified(nbar) * K * K / 4, rel=1e-10)


def test_two_compartments_match_the_full_theory_bifurcation():
    s, N = System(), 360
    nbar = N / s.W
    hs = np.array([0.8, 1.0, 1.2])
    x = np.unique(np.concatenate([np.geomspace(1e-4, 0.5, 60), 1 - np.geomspace(1e-4, 0.5, 60), [1.0]]))
    tab = flux_table(s, nbar * x, hs)
    b = bifurcation_h(2, tab, N, hs)
    ref = bifurcation_diagram(s, nbar, hs, theory="full", n_grid=120)
    asym = b.states[b.states.peaks == 1].sort_values("h")
    r = ref[ref.eps > 0].sort_values("h")
    np.testing.assert_allclose(asym.x0.to_numpy() - 0.5, r.eps.to_numpy(), atol=2e-5)
    assert asym.stable.all() and r.stable.all()


def test_generic_model_states_match_the_exact_simplified_ones():
    N, K, mu = 500, 3, 8.0
    m = SimplifiedFlux(N, mu)

    class Same(FluxModel):  # the same F, not recognised as SimplifiedFlux: the generic route
        N = m.N

        def _log_rate(self, n):
            return m.log_rate(n)

    tab = Same()
    a = stationary_states(compartments(K, m))
    b = stationary_states(compartments(K, tab))
    assert len(a) == len(b) == 5
    cols = [f"x{k}" for k in range(K)]
    np.testing.assert_allclose(b[cols].to_numpy(), a[cols].to_numpy(), atol=1e-8)
    np.testing.assert_array_equal(a.stable.to_numpy(), b.stable.to_numpy())


def _orbits_by_hand(K, j, ring):
    perms = [list(range(K)), list(range(K))[::-1]]
    if ring:
        perms = [[(k + s) % K for k in range(K)] for s in range(K)]
        perms += [p[::-1] for p in perms]
    seen = set()
    orbits = 0
    for high in itertools.combinations(range(K), j):
        v = tuple(int(k in high) for k in range(K))
        if v in seen:
            continue
        orbits += 1
        seen |= {tuple(v[p[k]] for k in range(K)) for p in perms}
    return orbits


@pytest.mark.parametrize("K,j,ring", [(3, 1, False), (5, 2, False), (6, 3, True), (7, 3, True), (6, 2, False)])
def test_arrangements_are_the_symmetry_orbits(K, j, ring):
    arr = arrangements(Geometry(K, ring), j)
    assert sum(m for _, m in arr) == math.comb(K, j)
    assert len(arr) == _orbits_by_hand(K, j, ring)
    assert all(p.count("1") == j for p, _ in arr)


def test_full_theory_saddle_node_against_a_bisection_on_existence():
    # K = 3, N = 540 (the disc case) with the paper's hydrodynamic flux: the fold in h
    # of the one-peaked branch, against a bisection in h on "log F(a) = log F((N-a)/2) has
    # a root a > N/3", the roots found by a scan in a refined by Brent's method
    s, N, K = System(), 540, 3
    nbar = N / s.W
    hs = np.linspace(0.3, 0.8, 6)
    x = np.unique(np.concatenate([np.geomspace(1e-4, 0.5, 60), 1 - np.geomspace(1e-4, 0.5, 60), [1.0]]))
    tab = flux_table(s, nbar * x, hs)
    b = bifurcation_h(K, tab, N, hs)
    folds = b.saddle_nodes[b.saddle_nodes.peaks == 1]
    assert len(folds) == 1
    h_sn = float(folds.h.iloc[0])
    W = s.W

    def gap(a, h):  # log F(N_hi) - log F(N_lo) with the table (all n here lie inside it)
        return tab.log(np.asarray(a) / W, h) - tab.log((N - np.asarray(a)) / (K - 1) / W, h)

    def exists(h):
        a = np.linspace(N / K + 1.0, N * (1 - 1e-3), 4000)
        g = gap(a, h)
        i = int(np.argmin(g))
        res = minimize_scalar(lambda t: float(gap(t, h)), bounds=(a[max(i - 1, 0)], a[min(i + 1, a.size - 1)]),
                              method="bounded", options={"xatol": 1e-10})
        return min(g.min(), res.fun) < 0

    lo, hi = 0.3, 0.8
    assert not exists(lo) and exists(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if exists(mid) else (mid, hi)
    assert h_sn == pytest.approx(0.5 * (lo + hi), abs=1e-8)
    assert b.uniform_instability is not None and b.uniform_instability > h_sn  # hysteresis
