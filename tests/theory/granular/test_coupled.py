"""Two compartments coupled through the slit: balances, symmetry, the flux model, and the
two-compartment disc reference (tests/validation/pair_slit.csv)."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

from reduced import System
from reduced.theory.granular import GranularFlux, slit_emission, solve_granular_profile, solve_pair

REF = Path(__file__).resolve().parents[2] / "validation" / "pair_slit.csv"
BOX = System(W=0.8)


def test_symmetric_pair_is_two_isolated_columns():
    p = solve_pair(BOX, 90, 90, 0.9)
    iso = solve_granular_profile(BOX, 90 / BOX.W)
    assert p.F_left == p.F_right
    assert p.E_left == 0.0 and p.E_right == 0.0
    F, G = slit_emission(iso, 0.9, BOX.S)
    assert p.F_left == pytest.approx(F, rel=1e-12)
    # effusion of the opening: S n sqrt(T/2 pi) averaged over |z - h| < S/2
    Fq = quad(lambda z: float(iso.n(z) * np.sqrt(iso.T(z) / (2 * math.pi))), 0.85, 0.95,
              epsabs=0, epsrel=1e-12)[0]
    assert F == pytest.approx(Fq, rel=1e-9)


@pytest.mark.parametrize("nl,h", [(143, 0.9), (30, 1.0), (110, 0.7)])
def test_energy_and_particle_balances_of_the_pair(nl, h):
    p = solve_pair(BOX, nl, 180 - nl, h)
    assert p.converged
    W_c = BOX.W - 2 * BOX.r
    # exchange through the slit cancels; what each column got is what the fluxes carry
    assert p.E_left + p.E_right == 0.0
    assert p.E_left * W_c == pytest.approx(p.G_right - p.G_left, rel=1e-7)
    # total floor power = total dissipation, each side by quadrature of its profile
    power = loss = 0.0
    for prof in (p.left, p.right):
        z_top = prof.z_range[1]
        pts = list(np.linspace(prof.z_floor, min(z_top, 6.0), 60)) + [h - BOX.S / 2, h + BOX.S / 2]
        loss += quad(lambda z: float(prof.dissipation(z)), prof.z_floor, z_top, points=sorted(pts),
                     limit=500, epsabs=0)[0] + float(prof.q(z_top))
        power += prof.Q
        # each column keeps its discs
        mass = quad(lambda z: float(prof.n(z)), prof.z_floor, z_top, points=sorted(pts), limit=500,
                    epsabs=0)[0] + prof.nbar_local * float(prof.mass_above(z_top))
        assert mass == pytest.approx(prof.nbar_local, rel=1e-7)
    assert loss == pytest.approx(power, rel=1e-6)
    assert p.energy_residual < 1e-6
    # the heat flux jumps by the slit's energy across the opening
    for prof, E in ((p.left, p.E_left), (p.right, p.E_right)):
        jump = float(prof.q(h + BOX.S / 2 + 1e-9)) - float(prof.q(h - BOX.S / 2 - 1e-9))
        between = quad(lambda z: float(prof.dissipation(z)), h - BOX.S / 2, h + BOX.S / 2)[0]
        assert jump == pytest.approx(E - between, abs=1e-6 * prof.Q)


def test_coupling_heats_the_dense_side_and_cools_the_dilute_side():
    iso = solve_pair(BOX, 143, 37, 0.9, coupled=False)
    p = solve_pair(BOX, 143, 37, 0.9)
    assert p.E_left > 0 > p.E_right
    assert p.left.T(0.9) > iso.left.T(0.9) and p.right.T(0.9) < iso.right.T(0.9)
    assert p.F_left > iso.F_left


def test_flux_model_interface(tmp_path):
    N, h = 40, 0.9
    m = GranularFlux(System(W=0.4), N, h, cache=tmp_path)
    ld, lu = m.log_rates()
    assert ld[0] == -np.inf and lu[-1] == -np.inf and np.all(np.isfinite(ld[1:]))
    n = np.arange(1, N)
    assert np.allclose(m.log_rate(n), [m.log_rate_pair(k, N - k) for k in n], rtol=0, atol=1e-12)
    # one solve gives both directions
    sol = solve_pair(System(W=0.4), 13, N - 13, h, tol=1e-10)
    assert m.log_rate(13.0) == pytest.approx(sol.log_F_left, abs=1e-6)
    assert m.log_rate(N - 13.0) == pytest.approx(sol.log_F_right, abs=1e-6)
    # off the line n_from + n_to = N the pair is solved directly
    off = solve_pair(System(W=0.4), 10.5, 25.0, h, tol=1e-10)
    assert m.log_rate_pair(10.5, 25.0) == pytest.approx(off.log_F_left, abs=1e-6)
    # the cache returns the same table
    again = GranularFlux(System(W=0.4), N, h, cache=tmp_path)
    assert again.info["from_cache"] and np.array_equal(again.log_flux, m.log_flux)


# -- against the two-compartment discs -------------------------------------------------

def pair_residuals():
    df = pd.read_csv(REF, comment="#")
    W, S, r = BOX.W, BOX.S, BOX.r
    x, w = np.polynomial.legendre.leggauss(8)
    rows = []
    for (h, lo), d in df.groupby(["h", "lo"]):
        nl = float(d.nl_mean.iloc[0])
        p = solve_pair(BOX, nl, 180 - nl, h)
        for side, prof, F in (("left", p.left, p.F_left), ("right", p.right, p.F_right)):
            ref = d[d.side == side].iloc[0]
            zz = h + 0.5 * S * x
            n, T = prof.n(zz), prof.T(zz)
            n_th = 0.5 * np.sum(w * n) * (W - 2 * r) / W     # per compartment width W
            T_th = np.sum(w * n * T) / np.sum(w * n)
            rows.append(dict(h=h, n_side=ref.n_side, dn=n_th / ref.n - 1, dT=T_th / ref["T"] - 1,
                             dF=F / ref.F - 1, F_se=ref.F_se / ref.F))
    return pd.DataFrame(rows)


def test_pair_against_discs_measured_residual():
    """The residual the coupled theory has today at the slit (issue 13 goal: 5%), measured
    over every occupation window the free disc runs visit (h = 0.7..1.0); the isolated
    columns miss T(h) by up to a factor 11 on the dilute side."""
    res = pair_residuals()
    assert res.dT.abs().max() < 0.32          # measured 0.293 (N_l = 170, h = 1.0)
    assert res.dn.abs().max() < 0.31          # measured 0.283 (N_l = 159, h = 0.9)
    assert res.dT.abs().median() < 0.07       # measured 0.052
    assert res.dF.abs().median() < 0.16       # measured 0.13
    # the theory's n(h) is low in every dense window: a systematic, not noise
    dense = res[res.n_side > 100]
    assert (dense.dn < 0).all()


@pytest.mark.xfail(strict=True, reason="issue 13 goal out of reach of Navier-Stokes: the dense "
                   "side inherits the column's floor-layer error (tests/theory/granular/test_column.py::"
                   "test_navier_stokes_heat_law_fails_on_the_discs_own_profiles), the dilute "
                   "side (n_side <= 40) is at floor Knudsen number >= 0.7")
def test_pair_within_five_percent_of_discs():
    res = pair_residuals()
    assert res.dT.abs().max() < 0.05 and res.dn.abs().max() < 0.05
