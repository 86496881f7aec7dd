"""The granular theory through the registry: theory="granular" works wherever theory= is
accepted, and what each function returns holds against an independent computation."""

import numpy as np
import pytest

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height
from reduced.theory.flux import HydroFlux, flux_table, slit_flux
from reduced.theory.granular import slit_emission, solve_granular_profile, solve_pair
from reduced.theory.profile import solve_profile

S = System(W=0.8)  # the crosscheck's box: N = 180 discs, Nbar = 225 as in the paper's Fig. 3
N = 180


@pytest.fixture(scope="module")
def model():
    return HydroFlux(S, N, 0.9, theory="granular")


def test_one_sided_functions_use_the_isolated_granular_column():
    prof = solve_profile(S, 100.0, theory="granular")
    assert type(prof).__name__ == "GranularProfile" and prof.success
    F_iso, _ = slit_emission(solve_granular_profile(S, 100.0), 0.9, S.S)
    assert slit_flux(S, 100.0, 0.9, theory="granular") == pytest.approx(F_iso, rel=1e-12)
    tab = flux_table(S, np.array([50.0, 80.0, 100.0, 150.0]), [0.7, 0.9], theory="granular", cache=False)
    assert np.exp(tab.log_flux[2, 1]) == pytest.approx(F_iso, rel=1e-12)


def test_the_coupled_flux_needs_the_other_load_and_differs_from_the_isolated_one():
    sol = solve_pair(S, 143.0, 37.0, 0.9)
    coupled = slit_flux(S, 143.0 / S.W, 0.9, theory="granular", nbar_other=37.0 / S.W)
    assert coupled == pytest.approx(sol.F_left, rel=1e-12)
    # the hot dilute side heats the dense side's upper layers: more flux than in isolation
    # (the discs: 0.87 through the slit against 0.54 for an isolated column of 144)
    assert coupled > 1.3 * slit_flux(S, 143.0 / S.W, 0.9, theory="granular")


def test_hydroflux_of_the_coupled_theory_is_the_flux_with_the_rest_on_the_other_side(model):
    n = np.array([20.0, 90.0, 143.0])
    np.testing.assert_allclose(model.log_rate(n), model.log_rate_pair(n, N - n), rtol=1e-12)
    direct = [solve_pair(S, k, N - k, 0.9).log_F_left for k in n]
    np.testing.assert_allclose(model.log_rate(n), direct, rtol=1e-8)
    with pytest.raises(AttributeError, match="one-sided"):
        HydroFlux(S, N, 0.9).log_rate_pair  # noqa: B018 (a one-sided flux ignores the receiver)


def test_the_diagram_balances_the_exact_coupled_fluxes_and_the_critical_height_separates_stabilities():
    nbar = N / S.W
    h_c = critical_height(S, nbar, theory="granular")
    d = bifurcation_diagram(S, nbar, [0.9 * h_c, 1.15 * h_c], theory="granular")
    sym = d[d.branch == "symmetric"].set_index("h")
    assert sym.stable.iloc[0] and not sym.stable.iloc[1]
    asym = d[(d.branch == "asymmetric") & (d.eps > 0)]
    assert len(asym) >= 1 and (asym.h > h_c).all()
    for r in asym.itertuples():  # eq. (stat) with exact, independent coupled solves
        nl, nr = N * (0.5 + r.eps), N * (0.5 - r.eps)
        a, b = solve_pair(S, nl, nr, r.h), solve_pair(S, nr, nl, r.h)
        assert a.log_F_left - b.log_F_left == pytest.approx(0.0, abs=1e-8)


def test_a_coupled_diagram_needs_a_whole_number_of_discs():
    with pytest.raises(ValueError, match="whole number of discs"):
        bifurcation_diagram(S, 225.3, [0.9], theory="granular")
