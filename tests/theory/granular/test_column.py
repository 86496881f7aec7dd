"""One granular column: the paper's theory as a limit, balances, the top asymptote, and
the disc reference (tests/validation/column_profiles.csv, made by make_reference.py)."""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import quad

from reduced import System
from reduced.theory.granular import GranularProfileError, exobase_mass, solve_granular_profile
from reduced.theory.granular.transport import conductivity, cooling_rate, density_coefficient
from reduced.theory.profile import solve_profile

REF = Path(__file__).resolve().parents[2] / "validation" / "column_profiles.csv"
PAPER = dict(coefficients="paper", floor="maxwellian", walls=False, z_floor=0.0, top="infinity")


@pytest.mark.parametrize("nbar", [30.0, 100.0, 225.0, 300.0])
def test_paper_theory_recovered_with_the_new_terms_off(nbar):
    s = System()
    ref = solve_profile(s, nbar)
    g = solve_granular_profile(s, nbar, **PAPER)
    z = np.concatenate([np.linspace(0.0, 3.0, 61), [5.0, 10.0]])
    for f in ("n", "T", "p", "q"):
        assert np.allclose(getattr(g, f)(z), getattr(ref, f)(z), rtol=1e-8, atol=0), f
    for a in ("T0", "n0", "Q"):
        assert getattr(g, a) == pytest.approx(getattr(ref, a), rel=1e-8), a
    assert g.T_top == pytest.approx(ref.T_top, rel=1e-8)


@pytest.mark.parametrize("nbar", [20.0, 100.0, 250.0])
@pytest.mark.parametrize("top", ["infinity", "exobase"])
def test_mass_and_energy_balances(nbar, top):
    s = System(W=0.8)
    p = solve_granular_profile(s, nbar, top=top)
    nb = nbar * s.W / (s.W - 2 * s.r)          # centres reach W - 2r
    assert p.nbar_local == pytest.approx(nb, rel=1e-15)
    assert p.Q == pytest.approx(s.v_b * s.g * nb, rel=1e-15)   # the floor's exact power
    z_top = p.z_range[1]
    pts = list(np.linspace(p.z_floor, min(z_top, 5.0), 40))
    if math.isfinite(p.z_exobase):
        pts.append(p.z_exobase)        # the lid's kink
    mass = quad(lambda z: float(p.n(z)), p.z_floor, z_top, points=pts, limit=400, epsabs=0)[0]
    mass += nb * float(p.mass_above(z_top))
    assert mass == pytest.approx(nb, rel=1e-7)
    loss = quad(lambda z: float(p.dissipation(z)), p.z_floor, z_top, points=pts, limit=400, epsabs=0)[0]
    loss += float(p.q(z_top))            # heat entering the dilute tail is dissipated there
    assert loss == pytest.approx(p.Q, rel=1e-6)
    # pressure is g times the mass above, and p = n T (1 + (1+e) phi chi)
    z = np.linspace(p.z_floor, 1.0, 7)
    assert np.allclose(p.p(z), s.g * nb * p.mass_above(z), rtol=1e-12)


def test_temperature_minimum_and_the_top_asymptote():
    # q -> 0 at the top with mu > 0 forces dT/dz -> g mu*/(kappa* - mu*) (dilute top)
    s = System()
    p = solve_granular_profile(s, 200.0)
    k, m = conductivity(0.0, s.e), density_coefficient(0.0, s.e)
    z = p.z_range[1] + 5.0
    slope = (p.T(z + 1e-3) - p.T(z - 1e-3)) / 2e-3
    assert slope == pytest.approx(s.g * m / (k - m), rel=1e-6)
    assert p.z_floor < p.z_min < 1.0 and p.T_min < p.T0
    # the paper's theory has no minimum: T falls monotonically to T_top
    q = solve_granular_profile(s, 200.0, **PAPER)
    zz = np.linspace(0, 3, 100)
    assert np.all(np.diff(q.T(zz)) < 1e-14)


def test_exobase_lid_is_isothermal():
    s = System()
    p = solve_granular_profile(s, 200.0, top="exobase")
    z_e = p.z_exobase
    assert float(p.mass_above(z_e)) * p.nbar_local == pytest.approx(exobase_mass(s), rel=1e-9)
    z = np.linspace(z_e + 0.01, z_e + 2.0, 9)
    assert np.allclose(p.T(z), p.T(z_e + 0.01), rtol=1e-9)


def test_refuses_columns_beyond_the_theory():
    s = System()
    with pytest.raises(GranularProfileError, match="area fraction"):
        solve_granular_profile(s, 600.0)
    with pytest.raises(ValueError, match="system.e"):
        solve_granular_profile(System(e=0.3), 100.0)
    with pytest.raises(ValueError, match="e must be < 1"):
        solve_granular_profile(System(e=1.0), 100.0)


def test_heights_outside_the_column_and_a_system_that_is_not_one():
    """Issue 24: a height below the floor gave a message that did not name the floor
    (z_floor); exobase_mass of a non-System raised AttributeError; far above the column
    the dissipation n^2 T^1.5 zeta was 0 * inf = NaN (n underflows, T overflows)."""
    s = System(W=0.8)
    p = solve_granular_profile(s, 100.0)
    with pytest.raises(ValueError, match=r"z must be >= z_floor = 0.01"):
        p.n([0.5, 0.0])
    with pytest.raises(ValueError, match="system must be a reduced.System"):
        exobase_mass("not a system")
    z = np.array([0.5, 1e300])
    d = p.dissipation(z)
    # n^2 T^1.5 falls as a power of z above the top (n ~ z^-(1+beta)/beta, T ~ z): 0 there
    assert d[1] == 0.0 and d[0] == float(p.dissipation(0.5)) > 0.0


# -- against the disc simulation ------------------------------------------------------

def column_residuals(top="infinity"):
    """Relative deviations theory/discs of n and T in every bin 0.02 < z <= 1 (the first
    bin, the floor's Knudsen layer, is reported apart)."""
    df = pd.read_csv(REF, comment="#")
    W = 1.6
    x, w = np.polynomial.legendre.leggauss(8)
    out = {}
    for nbar, d in df.groupby("Nbar"):
        s = System(W=W)
        p = solve_granular_profile(s, float(nbar), top=top)
        lo, hi = np.maximum(d.z_lo.values, s.r), d.z_hi.values
        zz = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * x[None, :]
        n, T = p.n(zz), p.T(zz)
        mass = (n * w).sum(1) * 0.5 * (hi - lo)
        n_th = mass / (d.z_hi.values - d.z_lo.values) * (W - 2 * s.r) / W   # per box width
        T_th = (n * T * w).sum(1) * 0.5 * (hi - lo) / mass
        keep = d.z_hi.values <= 1.0 + 1e-9
        out[nbar] = (0.5 * (lo + hi)[keep], n_th[keep] / d.n.values[keep] - 1,
                     T_th[keep] / d["T"].values[keep] - 1)
    return out


def test_column_against_discs_measured_residual():
    """The residual the theory has today (issue 13 goal: 5%); the disc data are
    independent of the theory, so this guards against regressions of the physics."""
    res = column_residuals()
    # measured max |theory/discs - 1| for 0.1 < z <= 1 (above the floor's Knudsen layer,
    # about two mean free paths), n and T, plus 0.03
    bounds = {50: (0.66, 0.35), 100: (0.38, 0.28), 150: (0.25, 0.22), 200: (0.29, 0.22),
              250: (0.36, 0.35), 300: (0.44, 0.62)}
    for nbar, (z, dn, dT) in res.items():
        inner = z > 0.1
        assert np.max(np.abs(dn[inner])) < bounds[nbar][0], nbar
        assert np.max(np.abs(dT[inner])) < bounds[nbar][1], nbar
    # the temperature at the slit heights of the dense compartments, Nbar 150..250
    for nbar in (150, 200, 250):
        z, dn, dT = res[nbar]
        sel = (z > 0.3) & (z < 0.7)
        assert np.max(np.abs(dT[sel])) < 0.13, nbar


def heat_flux_ratio(nbar):
    """(z, q_NS / q) on the discs' own column profile (column_profiles.csv): q is the
    heat flux the energy balance requires, the floor power v_b g nbar less the loss
    n T zeta of the discs' n and T below z (BDKS / Garzo-Dufty zeta); q_NS is the
    Navier-Stokes law -kappa dT/dz - mu dn/dz with the same coefficients, evaluated on the
    same profiles (central differences over the 0.02 bins). Densities are local (per
    width W - 2r that centres reach); the first bin holds centres only in [r, 0.02]."""
    df = pd.read_csv(REF, comment="#")
    d = df[df.Nbar == nbar].dropna()
    s = System(W=1.6)
    wc = s.W / (s.W - 2 * s.r)
    dz = (d.z_hi - d.z_lo).to_numpy(copy=True)
    n = d.n.to_numpy() * wc
    n[0] *= dz[0] / (dz[0] - s.r)
    dz[0] -= s.r
    T = d["T"].values
    z = 0.5 * (d.z_lo + d.z_hi).values
    phi = math.pi * s.r**2 * n
    loss = n * T * 4 * s.r * n * np.sqrt(math.pi * T) * cooling_rate(phi, s.e)
    q = s.v_b * s.g * nbar * wc - np.cumsum(loss * dz) + 0.5 * loss * dz
    kappa0 = np.sqrt(T / math.pi) / s.r
    q_ns = (-kappa0 * conductivity(phi, s.e) * np.gradient(T, z)
            - T * kappa0 / n * density_coefficient(phi, s.e) * np.gradient(n, z))
    return z, q_ns / q, loss, dz, wc


def test_navier_stokes_heat_law_fails_on_the_discs_own_profiles():
    """Why the 5% goal is out of reach of any Navier-Stokes column (issue 13): on the
    discs' measured n(z), T(z), the Navier-Stokes heat flux is 1.3-3.6 times the flux the
    energy balance leaves within 0.1 of the floor at Nbar 150..300 (floor Knudsen number
    0.12-0.25; 5-47 times at Nbar 50, 100), and still 1.2-1.9 times at z = 0.15-0.19.
    The discs' T falls that much faster than conduction needs: near the floor heat is
    carried by the discs the floor has just launched, over mean free paths comparable to
    the layer (a non-local, kinetic flux). A Navier-Stokes solution obeys the law, so its T
    cannot follow the discs' over that layer: at Nbar = 200 the discs' T drops from 0.343
    (z = 0.03) to 0.224 (z = 0.15); a profile within 5% of both ends drops by at least
    0.091, so its mean gradient is at least 0.76 of the discs', while with the right heat
    flux the law allows it 1/1.4-1/2.4 of theirs (kappa changes by a few % within 5% of
    the fields). The check is independent of the theory's profile, and the sink is right:
    the cooling rate on the discs' fields dissipates the floor power to within 4-8%."""
    s = System(W=1.6)
    for nbar in (50, 100, 150, 200, 250, 300):
        z, ratio, loss, dz, wc = heat_flux_ratio(nbar)
        if nbar >= 150:                    # the binned profile holds the whole column
            sink = np.sum(loss * dz) / (s.v_b * s.g * nbar * wc)
            assert 0.95 < sink < 1.10, nbar               # measured 1.04-1.08
        floor = (z > 0.02) & (z < 0.1)
        assert np.all(ratio[floor] > 1.25), nbar          # measured 1.29-47
        assert np.all(ratio[(z > 0.14) & (z < 0.2)] > 1.15), nbar   # measured 1.23-49


@pytest.mark.xfail(strict=True, reason="issue 13 goal out of reach of Navier-Stokes: on the discs' "
                   "own profiles the Navier-Stokes heat law is off by 1.3-3.6x near the floor "
                   "at Nbar 150-300 (test_navier_stokes_heat_law_fails_on_the_discs_own_profiles)")
def test_column_within_five_percent_of_discs():
    for nbar, (z, dn, dT) in column_residuals().items():
        assert np.max(np.abs(dn)) < 0.05 and np.max(np.abs(dT)) < 0.05, nbar


def knudsen_residuals():
    """Max |theory/discs - 1| of n and T over 0.2 < k^2 z < 0.75 for the columns of
    tests/validation/knudsen_profiles.csv (floor Knudsen number 0.18/k)."""
    df = pd.read_csv(REF.parent / "knudsen_profiles.csv", comment="#")
    out = {}
    for k, d in df.groupby("k"):
        s = System(r=float(d.r.iloc[0]), e=float(d.e.iloc[0]), v_b=float(d.v_b.iloc[0]), W=0.8)
        p = solve_granular_profile(s, float(d.N.iloc[0]) / s.W)
        z = 0.5 * (d.z_lo.values + d.z_hi.values)
        sel = (z * k * k > 0.2) & (z * k * k < 0.75)
        wc = (s.W - 2 * s.r) / s.W
        dn = p.n(z[sel]) * wc / d.n.values[sel] - 1
        dT = p.T(z[sel]) / d["T"].values[sel] - 1
        out[k] = (p.knudsen_floor, np.max(np.abs(dn)), np.max(np.abs(dT)), np.median(dT))
    return out


def test_discs_approach_the_theory_as_the_knudsen_number_falls():
    """At fixed shape parameter and temperature scale, the residual is a finite-Knudsen
    effect: it shrinks with the floor Knudsen number, and at Kn = 0.045 the bulk of the
    column (0.2 < z g/T_scale < 0.75) is within the 5% goal."""
    res = knudsen_residuals()
    kn = [res[k][0] for k in (1, 2, 4)]
    assert kn[0] > kn[1] > kn[2]
    for i in (1, 2):                      # n and T
        assert res[1][i] > res[2][i] > res[4][i]
    assert res[4][1] < 0.05 and res[4][2] < 0.05
    # the temperature deficit of the bulk is about proportional to Kn
    assert abs(res[2][3]) > 1.5 * abs(res[4][3])   # measured -6.3% and -2.9%


def test_papers_theory_does_not_approach_the_discs_as_the_knudsen_number_falls():
    """The paper's theory (p = n T, its floor law, no Enskog factors) stays off in the
    hydrodynamic limit: at Kn = 0.045 its n is 50% off where the granular theory is within
    4% (its better look at the paper's own parameters is a cancellation of errors)."""
    df = pd.read_csv(REF.parent / "knudsen_profiles.csv", comment="#")
    d = df[df.k == 4]
    s = System(r=float(d.r.iloc[0]), e=float(d.e.iloc[0]), v_b=float(d.v_b.iloc[0]), W=0.8)
    p = solve_profile(s, float(d.N.iloc[0]) / s.W)
    z = 0.5 * (d.z_lo.values + d.z_hi.values)
    sel = (z * 16 > 0.2) & (z * 16 < 0.75)
    assert np.max(np.abs(p.n(z[sel]) / d.n.values[sel] - 1)) > 0.3
