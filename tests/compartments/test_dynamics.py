"""The cluster's hop from one end of a row to the other: direct SSA first passages and
forward flux sampling (reduced.compartments.dynamics) against the exact mean
first-passage time of the composition lattice."""

import numpy as np
import pytest

from reduced.compartments import compartments, mfpt
from reduced.compartments.dynamics import CompartmentDynamics, cluster_start, order
from reduced.rare import direct_mfpt, splitting_mfpt
from reduced.theory.models import SimplifiedFlux


@pytest.fixture(scope="module")
def hop():
    N = 16
    c = compartments(3, SimplifiedFlux(N, 8.0))
    d = CompartmentDynamics(c)
    exact = mfpt(c, d.start, lambda st: order(st, 3, N) >= d.eps_target - 1e-12)
    return d, exact.mfpt


def test_order_and_start():
    c = compartments(4, SimplifiedFlux(12, 20.0))
    assert order([12, 0, 0, 0]) == -0.5 and order([0, 0, 0, 12]) == 0.5
    assert order([3, 3, 3, 3]) == 0.0
    s = cluster_start(c)
    assert s.sum() == 12 and s[0] == s.max()


@pytest.mark.parametrize("args, name", [
    (([-1, 5, 8],), "states"),        # a negative count gave eps = 0.6
    (([0, 0, 0],), "states"),         # 0 / 0
    (([1.5, 2.0, 0.0],), "states"),
    (([3],), "states"),
    (([1, 2, 3], 4), "K"),
    (([1, 2, 3], None, 7), "N"),      # not compositions of N
])
def test_order_refuses_what_is_not_a_composition(args, name):
    with pytest.raises(ValueError, match=name):
        order(*args)


def test_order_of_a_batch_is_the_centre_of_mass():
    s = np.array([[4, 0, 0], [0, 4, 0], [1, 1, 2], [0, 0, 4]])
    expect = [-0.5, 0.0, 5 / 8 - 0.5, 0.5]  # (N_1 + 2 N_2) / 8 - 1/2
    assert np.array_equal(order(s, 3, 4), expect) and np.array_equal(order(s), expect)
    assert order(np.zeros((0, 3), np.int64), 3, 4).shape == (0,)


def test_direct_passages_against_lattice(hop):
    d, exact = hop
    r = direct_mfpt(d, d.eps_start, d.eps_target, n_runs=1000, rng=1)
    assert abs(r.mfpt - exact) < 4 * r.stderr, (r.mfpt, r.stderr, exact)
    assert r.stderr < 0.05 * exact


def test_ffs_against_lattice(hop):
    d, exact = hop
    f = splitting_mfpt(d, d.eps_start, d.eps_target, n_trials=400, n_replicas=16, rng=2, progress=False)
    assert abs(f.mfpt - exact) < 4 * f.stderr, (f.mfpt, f.stderr, exact)
    assert f.stderr < 0.2 * exact


def test_trials_conserve_and_stop():
    c = compartments(3, SimplifiedFlux(20, 6.0))
    d = CompartmentDynamics(c, start=[20, 0, 0])
    st = d.initial(-0.5, 50)
    tr = d.run_until(st, -np.inf, 0.0, d.streams(np.random.SeedSequence(3)))
    ends = np.asarray(tr[0])
    np.testing.assert_array_equal(ends.sum(axis=1), 20)
    assert np.all(tr[2] == 1) and np.all(d.order(ends) >= 0.0) and np.all(d.order(ends) < 0.0 + 1.0 / 40 + 1e-12)
    with pytest.raises(ValueError, match="start"):
        CompartmentDynamics(c, start=[10, 10, 1])


def test_ffs_through_the_middle_cluster_against_lattice():
    """K = 3, N = 14, mu = 9: the hop passes through the middle-cluster state, as probable
    as the start and long-lived. From the default start (N, 0, 0) the cycles are
    renewals and the estimator counts the time spent there (exact MFPT 1.60e6; the
    basin-trajectory estimator, markov_in_order = False, gave 1.02e6 +- 9.5e4 here,
    -6.2 SE, before the default changed)."""
    N = 14
    c = compartments(3, SimplifiedFlux(N, 9.0))
    d = CompartmentDynamics(c)
    assert d.markov_in_order and list(d.start) == [N, 0, 0] and d.eps_start == -0.5
    exact = mfpt(c, d.start, lambda st: order(st, 3, N) >= d.eps_target - 1e-12).mfpt
    f = splitting_mfpt(d, d.eps_start, d.eps_target, n_trials=200, n_replicas=16, rng=2, progress=False)
    assert abs(f.mfpt - exact) < 4 * f.stderr, (f.mfpt, f.stderr, exact)
    assert f.stderr < 0.2 * exact
    assert not CompartmentDynamics(c, start=[13, 1, 0]).markov_in_order
