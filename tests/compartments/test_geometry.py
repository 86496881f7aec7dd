"""Geometry and flux of K compartments: slits, Laplacian, the product/generator case, and
bad input refused with the parameter named (hostile inputs through tests/hostile.py)."""

from hypothesis import given, settings
import numpy as np
import pytest

from reduced import System
from reduced.compartments import (
    Compartments,
    CompositionLattice,
    Geometry,
    bifurcation_h,
    bifurcation_mu,
    cluster_fraction_distribution,
    cluster_law,
    cluster_passage,
    compartments,
    eigenvalues,
    flow,
    generator,
    jacobian,
    lattice_law,
    mfpt,
    saddle_node_mu,
    stationary_law,
    stationary_states,
)
from reduced.theory.flux import HydroFlux
from reduced.theory.models import SimplifiedFlux

from .. import naive_compartments as naive
from ..hostile import HOSTILE, hostile_values, meets_contract, small_limits


def test_slits_of_row_and_ring():
    row = Geometry(4)
    assert row.n_slits == 3 and row.slits.tolist() == [[0, 1], [1, 2], [2, 3]]
    ring = Geometry(4, ring=True)
    assert ring.n_slits == 4 and ring.slits.tolist()[-1] == [3, 0]
    L = Geometry(3).laplacian()
    np.testing.assert_array_equal(L, [[1, -1, 0], [-1, 2, -1], [0, -1, 1]])
    np.testing.assert_array_equal(Geometry(5, ring=True).laplacian().sum(axis=1), 0)


@pytest.mark.parametrize("kwargs,name", [
    (dict(K=1), "K"), (dict(K=2.5), "K"), (dict(K=True), "K"), (dict(K=2, ring=True), "K"),
    (dict(K=3, ring="yes"), "ring"), (dict(K=3, h=[1.0]), "h"), (dict(K=3, h=-0.1), "h"),
    (dict(K=3, h=[1.0, float("nan")]), "h"), (dict(K=3, h=0.05, system=System()), "h"),
    (dict(K=3, h=1.0, system="paper"), "system"),
])
def test_bad_geometry_is_refused_with_the_parameter_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Geometry(**kwargs)


def test_heights_one_per_wall_and_counts():
    g = Geometry(3, h=[0.8, 1.1], system=System())
    assert g.h == (0.8, 1.1)
    assert Geometry(4, ring=True, h=0.9).h == (0.9,) * 4
    np.testing.assert_array_equal(g.counts([3, 4, 5], 12), [3, 4, 5])
    with pytest.raises(ValueError, match="counts must sum to N = 12"):
        g.counts([3, 4, 4], 12)
    with pytest.raises(ValueError, match="counts"):
        g.counts([3, 9], 12)
    with pytest.raises(ValueError, match="counts"):
        g.counts([3, -1, 10], 12)


def test_flux_models_are_checked_against_the_geometry():
    m = SimplifiedFlux(30, 5.0)
    with pytest.raises(ValueError, match="flux"):
        compartments(3, [m, m, m])  # a row of 3 has 2 slits
    with pytest.raises(ValueError, match="share one N"):
        compartments(3, [m, SimplifiedFlux(31, 5.0)])
    with pytest.raises(ValueError, match="flux"):
        compartments(3, "simplified")
    s = System()
    hf = [HydroFlux(s, 20, 0.8), HydroFlux(s, 20, 1.1)]
    c = compartments(3, hf)
    assert c.geometry.h == (0.8, 1.1) and c.case == "generator"  # different heights: different shapes
    with pytest.raises(ValueError, match="differs from the geometry"):
        Compartments(Geometry(3, h=[0.8, 1.0]), hf)


def test_the_case_of_a_result():
    m = SimplifiedFlux(20, 6.0)
    assert compartments(4, m).case == "product"
    assert compartments(3, [m, SimplifiedFlux(20, 6.5)]).case == "generator"
    pair = compartments(3, naive.CoupledFlux(20, 6.0, 1.0))
    assert pair.case == "generator" and pair.pair
    assert stationary_law(pair).case == "generator"


# ---------------------------------------------------------------- hostile inputs

M = SimplifiedFlux(12, 8.0)
C3 = compartments(3, M)


def _lf(n, h):
    with np.errstate(divide="ignore"):
        return 2 * np.log(np.asarray(n, dtype=float)) - 5.0 * np.asarray(h) * (np.asarray(n, dtype=float) / 50) ** 2


class _Generic(SimplifiedFlux.__mro__[1]):  # a FluxModel that is not a SimplifiedFlux
    N = 12

    def _log_rate(self, n):
        return M.log_rate(n)


CALLS = {
    "K": lambda v: Geometry(v),
    "ring": lambda v: Geometry(3, ring=v),
    "h": lambda v: Geometry(3, h=v),
    "system": lambda v: Geometry(3, h=1.0, system=v),
    "flux": lambda v: compartments(3, v),
    "model": lambda v: cluster_fraction_distribution(v, 3),
    "K ": lambda v: cluster_fraction_distribution(M, v),
    "K  ": lambda v: saddle_node_mu(v),
    "mus": lambda v: bifurcation_mu(3, v),
    "compartments": lambda v: stationary_law(v),
    "compartments ": lambda v: cluster_law(v),
    "compartments  ": lambda v: lattice_law(v),
    "compartments   ": lambda v: generator(v),
    "compartments    ": lambda v: stationary_states(v),
    "lattice": lambda v: mfpt(C3, [4, 4, 4], [12, 0, 0], lattice=v),
    "destination": lambda v: cluster_passage(C3, destination=v),
    "n  ": lambda v: jacobian(C3, v),
    "K   ": lambda v: bifurcation_mu(v, [5.0]),
    "ring ": lambda v: bifurcation_mu(3, [5.0], ring=v),
    "start": lambda v: mfpt(C3, v, [12, 0, 0]),
    "target": lambda v: mfpt(C3, [4, 4, 4], v),
    "n": lambda v: flow(C3, v),
    "n ": lambda v: eigenvalues(C3, v),
    "N": lambda v: CompositionLattice(3, v),
    "source": lambda v: cluster_passage(C3, source=v),
    "fraction": lambda v: cluster_passage(C3, fraction=v),
    "n_grid": lambda v: stationary_states(compartments(3, _Generic()), n_grid=v),
}


@pytest.mark.parametrize("name", sorted(CALLS))
@settings(HOSTILE)
@given(value=hostile_values())
def test_hostile_inputs(monkeypatch, name, value):
    small_limits(monkeypatch)
    meets_contract(lambda: CALLS[name](value), name.strip())


SLOW = {
    "hs": lambda v: bifurcation_h(3, _lf, 50, v, h_range=(0.2, 3.0), n_grid=30),
    "h_range": lambda v: bifurcation_h(3, _lf, 50, [1.0], h_range=v, n_grid=30),
    "x_lo_min": lambda v: bifurcation_h(3, _lf, 50, [1.0], h_range=(0.2, 3.0), x_lo_min=v, n_grid=30),
    "flux": lambda v: bifurcation_h(3, v, 50, [1.0], h_range=(0.2, 3.0), n_grid=30),
}


@pytest.mark.parametrize("name", sorted(SLOW))
@settings(HOSTILE, max_examples=25)
@given(value=hostile_values())
def test_hostile_inputs_of_the_h_diagram(monkeypatch, name, value):
    small_limits(monkeypatch)
    meets_contract(lambda: SLOW[name](value), name)
