"""The simplified theory's branch as the figures draw it: on the exact root everywhere,
from (h_c, 0), and dense enough that the drawn polyline has no kinks."""

import math

import numpy as np
import pytest

from analysis.studies.theory import simplified_branch
from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram

NBAR = 225.0


def _chord_error(h, eps, system):
    """Largest distance in eps between the polyline through (h, eps) and the exact root
    (``2 eps`` solves ``x = tanh(mu x / 4)``, found by bisection here) at each chord's
    middle."""
    worst = 0.0
    for a, b, ea, eb in zip(h[:-1], h[1:], eps[:-1], eps[1:]):
        mu = system.mu(0.5 * (a + b), NBAR)
        lo, hi = 1e-300, 1.0 - 1e-16  # x - tanh(mu x / 4) < 0 below the root (mu > 4)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if mid - math.tanh(mu * mid / 4.0) < 0.0 else (lo, mid)
        worst = max(worst, abs(0.5 * (ea + eb) - 0.25 * (lo + hi)))
    return worst


def test_the_branch_is_the_exact_root_from_the_critical_height():
    s = System()
    h_c = s.h_critical_simplified(NBAR)
    b = simplified_branch(s, NBAR, 2.5 * h_c)
    assert b.h.iloc[0] == pytest.approx(h_c, rel=1e-15) and b.eps.iloc[0] == pytest.approx(0.0, abs=1e-7)
    assert b.h.iloc[-1] == pytest.approx(2.5 * h_c, rel=1e-15)
    assert np.all(np.diff(b.h) > 0) and np.all(np.diff(b.eps) >= 0)
    x = 2.0 * b.eps.to_numpy()[1:]
    np.testing.assert_allclose(np.arctanh(x), b.mu.to_numpy()[1:] * x / 4.0, rtol=1e-12)  # eq. (dte)
    np.testing.assert_allclose(b.mu, [s.mu(h, NBAR) for h in b.h], rtol=1e-15)


def test_the_drawn_branch_has_no_kinks_where_the_scene_grid_had_them():
    s = System()
    h_c = s.h_critical_simplified(NBAR)
    b = simplified_branch(s, NBAR, 2.5 * h_c)
    # fig3's axes span 0.52 in eps over ~500 pixels: 5e-4 is half a pixel
    assert _chord_error(b.h.to_numpy(), b.eps.to_numpy(), s) < 5e-4
    # the heights of the scenes' tables (fig3: 40 even ones, its quick variant 12, with 12
    # crowding on h_c) miss the curve by several pixels: the test can tell a kinked branch
    for n_h in (40, 12):
        hs = np.unique(np.r_[np.linspace(0.3 * h_c, 2.5 * h_c, n_h), h_c * (1.0 + np.geomspace(1e-5, 0.1, 12))])
        table = bifurcation_diagram(s, NBAR, hs, theory="simplified")
        upper = table.groupby("h").eps.max()  # eps* >= 0 at each height, as fig3 drew it
        assert _chord_error(upper.index.to_numpy(), upper.to_numpy(), s) > 3e-3, n_h


def test_no_branch_below_the_critical_height():
    s = System()
    assert simplified_branch(s, NBAR, 0.9 * s.h_critical_simplified(NBAR)).empty
