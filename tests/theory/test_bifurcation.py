import math

import numpy as np
import pytest

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height, eps_leading_order, simplified_root
from reduced.theory.flux import log_slit_flux, slit_flux

NBAR = 225.0


def test_simplified_critical_height_is_mu_equals_4():
    s = System()
    closed = 4 * s.v_b**2 / (4 * math.pi * s.g * s.r**2 * (1 - s.e) ** 2 * NBAR**2)
    assert critical_height(s, NBAR, theory="simplified") == pytest.approx(closed, rel=1e-12)


def test_simplified_roots_balance_the_constant_temperature_flux():
    s = System()
    df = bifurcation_diagram(s, NBAR, np.linspace(0.3, 2.0, 18), theory="simplified")
    for row in df.itertuples():
        fl, fr = slit_flux(s, NBAR * np.array([0.5 + row.eps, 0.5 - row.eps]), row.h, theory="simplified")
        assert fl == pytest.approx(fr, rel=1e-12)
    # one symmetric state per h; two asymmetric ones exactly where mu > 4
    assert (df.branch == "symmetric").sum() == 18
    asym = df[df.branch == "asymmetric"]
    assert np.all(asym.mu > 4) and len(asym) == 2 * np.sum(df[df.branch == "symmetric"].mu > 4)
    assert np.all(asym.stable) and np.all(df[df.branch == "symmetric"].stable == (df[df.branch == "symmetric"].mu <= 4))


def test_leading_order_is_the_limit_of_the_exact_root():
    ratios = [simplified_root(4 + d) / eps_leading_order(4 + d) for d in (1e-1, 1e-2, 1e-3, 1e-4)]
    errs = [abs(r - 1) for r in ratios]
    assert all(a > b for a, b in zip(errs, errs[1:])) and errs[-1] < 1e-4
    assert simplified_root(3.9) == 0.0
    # far above the pitchfork the exact root departs from the leading order quickly
    assert simplified_root(8.0) < 0.5 and eps_leading_order(8.0) > 0.5
    with pytest.raises(ValueError, match="mu"):
        eps_leading_order(3.0)


def _fd_dF(s, nbar_side, h, d=1e-5):
    return (slit_flux(s, nbar_side * (1 + d), h) - slit_flux(s, nbar_side * (1 - d), h)) / (2 * d * nbar_side)


def test_full_diagram_balances_fluxes_and_stability_follows_dF():
    s = System()
    hs = np.linspace(0.4, 1.4, 11)
    df = bifurcation_diagram(s, NBAR, hs)
    assert (df.branch == "symmetric").sum() == hs.size
    for row in df.itertuples():
        nl, nr = NBAR * (0.5 + row.eps), NBAR * (0.5 - row.eps)
        lf = log_slit_flux(s, np.array([nl, nr]), row.h)
        assert abs(lf[0] - lf[1]) < 1e-9
        assert row.stable == (_fd_dF(s, nl, row.h) + _fd_dF(s, nr, row.h) > 0)
    # a pitchfork: asymmetric states exist exactly where the symmetric one is unstable
    sym = df[df.branch == "symmetric"].set_index("h")
    for h, group in df[df.branch == "asymmetric"].groupby("h"):
        assert not sym.loc[h, "stable"]
        assert len(group) == 2 and np.all(group.stable)


def test_full_critical_height_separates_stable_from_unstable():
    s = System()
    hc = critical_height(s, NBAR)
    assert _fd_dF(s, NBAR / 2, hc * (1 - 1e-4)) > 0 > _fd_dF(s, NBAR / 2, hc * (1 + 1e-4))


def test_full_critical_height_tends_to_simplified_as_e_to_1():
    gaps = []
    for e in (0.95, 0.99, 0.999):
        s = System(e=e)
        gaps.append(abs(critical_height(s, NBAR) / critical_height(s, NBAR, theory="simplified") - 1))
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 0.01


def test_invalid_arguments():
    s = System()
    with pytest.raises(ValueError, match="theory"):
        bifurcation_diagram(s, NBAR, [0.5], theory="exact")
    with pytest.raises(ValueError, match="nbar"):
        critical_height(s, 0.0)
    with pytest.raises(ValueError, match="hs"):
        bifurcation_diagram(s, NBAR, [-0.5])
