"""Exact mean first-passage times on the composition lattice, against reduced.chain.exact's
birth-death sums (K = 2, up to 1e19), a dense linear solve of the backward equation
built from the hopping rule (tests/naive_compartments.py), and the symmetries of the
row and the ring."""

import numpy as np
import pytest

from reduced.chain import exact
from reduced.compartments import cluster_passage, compartments, mfpt
from reduced.compartments.lattice import CompositionLattice
from reduced.theory.models import SimplifiedFlux

from .. import naive_compartments as naive


@pytest.mark.parametrize("N,mu,a,b", [(40, 6.0, 20, 33), (40, 6.0, 33, 7), (60, 7.0, 51, 9), (100, 7.0, 85, 15)])
def test_two_compartments_reproduce_the_birth_death_mfpt(N, mu, a, b):
    m = SimplifiedFlux(N, mu)
    r = mfpt(compartments(2, m), [a, N - a], [b, N - b])
    assert r.mfpt == pytest.approx(exact.mfpt(m, a, b), rel=1e-12)
    assert r.residual < 1e-12


def test_pair_model_mfpt_with_two_compartments():
    m = naive.CoupledFlux(50, 7.0, 2.0)
    r = mfpt(compartments(2, m), [42, 8], [8, 42])
    assert r.mfpt == pytest.approx(exact.mfpt(m, 42, 8), rel=1e-11)


@pytest.mark.parametrize("ring,kind", [(False, "simplified"), (True, "simplified"), (False, "pair"), (False, "heights")])
def test_mfpt_against_a_dense_solve(ring, kind):
    K, N = 3, 12
    n_slits = K if ring else K - 1
    if kind == "simplified":
        models = [SimplifiedFlux(N, 8.0)] * n_slits
    elif kind == "pair":
        models = [naive.CoupledFlux(N, 8.0, 2.0)] * n_slits
    else:
        models = [SimplifiedFlux(N, 6.0), SimplifiedFlux(N, 9.0)]
    comps, Q = naive.dense_generator(models, K, ring, N)
    index = {c: i for i, c in enumerate(comps)}
    target = [index[c] for c in comps if c[2] >= 10]
    expect = naive.dense_mfpt(Q, index[(11, 1, 0)], target)
    r = mfpt(compartments(K, models, ring=ring), [11, 1, 0], lambda st: st[:, 2] >= 10)
    assert r.mfpt == pytest.approx(expect, rel=1e-9)
    assert r.n_target == len(target)
    # the same target given as a list of compositions
    r2 = mfpt(compartments(K, models, ring=ring), [11, 1, 0], [c for c in comps if c[2] >= 10])
    assert r2.mfpt == r.mfpt


def test_cluster_passage_is_symmetric_along_the_row_and_round_the_ring():
    m = SimplifiedFlux(24, 9.0)
    row = compartments(4, m)
    a = cluster_passage(row, source=0, destination=3)
    b = cluster_passage(row, source=3, destination=0)
    assert a.mfpt == pytest.approx(b.mfpt, rel=1e-11)
    assert a.start[0] == a.start.max()
    ring = compartments(4, m, ring=True)
    c = cluster_passage(ring, source=0, destination=1)
    d = cluster_passage(ring, source=2, destination=3)
    assert c.mfpt == pytest.approx(d.mfpt, rel=1e-11)
    # the ring's neighbour is nearer than the row's far end
    assert c.mfpt < a.mfpt


def test_times_are_zero_on_the_target_and_positive_off_it():
    comp = compartments(3, SimplifiedFlux(15, 6.0))
    r = mfpt(comp, [5, 5, 5], [15, 0, 0])
    lat = r.lattice
    assert r.times[lat.index(np.array([15, 0, 0]))] == 0.0
    assert np.all(np.delete(r.times, lat.index(np.array([15, 0, 0]))) > 0)
    assert isinstance(lat, CompositionLattice) and lat.size == 136


def test_cluster_passage_fraction_sets_the_target():
    comp = compartments(3, SimplifiedFlux(20, 8.0))
    r = cluster_passage(comp, fraction=0.5)
    assert r.n_target == sum(1 for c in naive.compositions(20, 3) if c[2] >= 10)
    full = cluster_passage(comp)
    assert r.mfpt < full.mfpt  # half a cluster arrives before a whole one
