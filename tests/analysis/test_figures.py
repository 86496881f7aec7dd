"""The bifurcation figure draws the symmetric state eps = 0, a state of both theories,
once: its pieces tile the heights without overlap and change style at the critical
heights, where the theories' tables change its stability."""

import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
import pytest

from analysis.figures import bifurcation_figure
from analysis.studies.theory import simplified_branch
from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height

NBAR = 225.0


def _zero_lines(ax):
    return sorted((ln for ln in ax.lines if len(ln.get_ydata()) and np.all(np.asarray(ln.get_ydata()) == 0.0)),
                  key=lambda ln: min(ln.get_xdata()))


def test_eps_zero_is_drawn_once_with_the_stability_of_each_theory():
    # two tables with different critical heights; the second stands in for the full theory
    simple, other = System(), System(e=0.96)
    hs = np.linspace(0.2, 1.4, 25)
    t_s = bifurcation_diagram(simple, NBAR, hs, theory="simplified")
    t_o = bifurcation_diagram(other, NBAR, hs, theory="simplified")
    hc_s, hc_o = (critical_height(s, NBAR, theory="simplified") for s in (simple, other))
    assert hc_s < hc_o
    fig = bifurcation_figure(t_o, t_s, pd.DataFrame({"h": [], "eps": []}), {"full": hc_o, "simplified": hc_s},
                             simplified_branch=simplified_branch(simple, NBAR, 1.4))
    ax = fig.axes[0]
    pieces = _zero_lines(ax)
    spans = [(min(ln.get_xdata()), max(ln.get_xdata())) for ln in pieces]
    assert spans == [pytest.approx((0.2, hc_s)), pytest.approx((hc_s, hc_o)), pytest.approx((hc_o, 1.4))]
    # stable in both (solid), in the "full" one alone (its colour, dash-dot), in neither (dashed)
    assert [ln.get_linestyle() for ln in pieces] == ["-", "-.", "--"]
    assert mcolors.same_color(pieces[1].get_color(), "C0")
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "eps = 0, stable in the full theory only" in labels
    assert sum(lab.startswith("eps = 0") for lab in labels) == 3
    # the tables agree: eps = 0 is stable below each theory's critical height, unstable above
    for table, h_c in ((t_s, hc_s), (t_o, hc_o)):
        sym = table[table.branch == "symmetric"]
        assert (sym.stable == (sym.h < h_c)).all()
