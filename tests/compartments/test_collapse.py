"""The bottleneck law of a cluster past its saddle-node (reduced.compartments.collapse),
against the mean-field flow integrated directly and an exact quadrature for K = 2."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from reduced.compartments import compartments, saddle_node_mu
from reduced.compartments.collapse import bottleneck, cluster_lifetime, reduced_lifetime
from reduced.theory.models import SimplifiedFlux


@pytest.mark.parametrize("K", [3, 4, 5])
def test_zero_mode_of_the_fold(K):
    """v and w are the right and left null vectors of J = -L diag(g') on sum dx = 0."""
    b = bottleneck(K)
    assert b.mu_sn == saddle_node_mu(K)
    x, mu = b.x, b.mu_sn
    assert math.isclose(x.sum(), 1.0, rel_tol=1e-12)
    g1 = (2 * x - 2 * mu * x ** 3) * np.exp(-mu * x * x)
    L = np.diag([1.0] + [2.0] * (K - 2) + [1.0]) - np.eye(K, k=1) - np.eye(K, k=-1)
    J = -L @ np.diag(g1)
    v = 1.0 / g1
    assert abs(v.sum()) < 1e-9 * np.abs(v).sum()  # the fold condition
    assert np.linalg.norm(J @ v) < 1e-9 * np.linalg.norm(J) * np.linalg.norm(v)


def test_lifetime_approaches_the_bottleneck_law():
    """T (mu_sn - mu)^(1/2) -> pi / sqrt(a b): the normal form's prefactor against the
    flow integrated directly, extrapolated with the next two orders
    (T sqrt(dmu) = P + C dmu^(1/2) + E dmu: the finite time to reach and to leave the ghost)."""
    b = bottleneck(3)
    dmu = b.mu_sn * np.array([1e-4, 1e-5, 1e-6])
    T = np.array([reduced_lifetime(3, b.mu_sn - x) for x in dmu])
    scaled = T * np.sqrt(dmu)
    assert abs(scaled[-1] / b.prefactor - 1) < 1e-3
    P, C, E = np.linalg.solve(np.stack([np.ones(3), np.sqrt(dmu), dmu], axis=1), scaled)
    assert abs(P / b.prefactor - 1) < 1e-4


def test_a_stable_cluster_does_not_collapse():
    assert reduced_lifetime(3, 7.0) == math.inf  # mu_sn = 6.55 < 7 < 9


def test_two_compartments_against_quadrature():
    """K = 2: dN_0/dt = F(N - N_0) - F(N_0), so t = int dn / (F(n) - F(N - n)) from the
    threshold to N."""
    N, mu, thr = 200, 3.0, 0.7
    m = SimplifiedFlux(N, mu)
    F = lambda n: math.exp(float(m.log_rate(n)))
    exact = quad(lambda n: 1.0 / (F(n) - F(N - n)), thr * N, N, epsabs=0, epsrel=1e-11)[0]
    got = cluster_lifetime(compartments(2, m), thr)
    assert math.isclose(got, exact, rel_tol=1e-7)


@pytest.mark.parametrize("call, name", [
    (lambda: bottleneck(2), "K"),
    (lambda: bottleneck(1.5), "K"),
    (lambda: cluster_lifetime(compartments(3, SimplifiedFlux(30, 5.0)), 1.0), "threshold"),
    (lambda: cluster_lifetime(compartments(3, SimplifiedFlux(30, 5.0)), float("nan")), "threshold"),
    (lambda: cluster_lifetime(compartments(3, SimplifiedFlux(30, 5.0)), 0.5, source=3), "source"),
    (lambda: cluster_lifetime(compartments(3, SimplifiedFlux(30, 5.0)), 0.5, t_max=-1.0), "t_max"),
    (lambda: reduced_lifetime(3, -1.0), "mu"),
])
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()
