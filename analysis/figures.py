"""Figures drawn from what the stages computed (no physics here), as functions that
return matplotlib Figures (no pyplot state).

- :func:`profiles_figure`: the analogue of the paper's Fig. 2, n(z) and T(z) of one
  column from the full theory and the constant-temperature solution (eq. const), and
  optionally a simulated column;
- :func:`bifurcation_figure`: the analogue of Fig. 3, eps against h from the full theory,
  the simplified theory's exact roots and its leading order, stable branches solid and
  unstable ones dashed, with the critical heights; the symmetric state eps = 0, a state
  of both theories, drawn once (:func:`symmetric_state`).
"""

from itertools import pairwise

from matplotlib.figure import Figure
import numpy as np


def profiles_figure(full, const, *, title="", simulation=None, granular=None):
    """n(z) and T(z) of a column. ``full``, ``const``: tables with columns z, n, T (the
    full theory and eq. const); ``simulation``: an optional measured table z, n, T;
    ``granular``: an optional table of the granular theory."""
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    ax_n, ax_T = fig.subplots(1, 2)
    for ax, col, label in ((ax_n, "n", "density n(z)  [discs / L^2]"), (ax_T, "T", "temperature T(z)  [L g]")):
        ax.plot(full.z, full[col], "-", color="C0", label="paper's theory (eqs. equ-bound)")
        ax.plot(const.z, const[col], "--", color="C1", label="constant T (eq. const)")
        if granular is not None:
            ax.plot(granular.z, granular[col], "-.", color="C2", label="granular hydrodynamics")
        if simulation is not None:
            ax.plot(simulation["z"], simulation[col], "o", ms=3, color="k", label="disc simulation")
        ax.set_xlabel("height z  [L]")
        ax.set_ylabel(label)
    ax_n.legend(loc="upper right")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def _stable_at(table, h):
    """Stability of a table's symmetric state at the tabulated height nearest ``h``."""
    sym = table[table.branch == "symmetric"]
    return bool(sym.stable.iloc[int(np.abs(sym.h.to_numpy() - h).argmin())])


def symmetric_state(ax, tables, colors, critical, h_range):
    """Draw eps = 0 once for all theories (it is a state of every one): solid where it is
    stable in all, dash-dot in the colour of the theories in which alone it is stable,
    dashed where it is unstable in all; the stability changes at the critical heights.
    ``tables``: {theory: bifurcation table}."""
    lo, hi = h_range
    cuts = sorted({lo, hi} | {h for h in critical.values() if lo < h < hi})
    names, seen = list(tables), set()
    for a, b in pairwise(cuts):
        stable = [n for n in names if _stable_at(tables[n], 0.5 * (a + b))]
        every = " (every theory)" if len(names) > 1 else ""
        if len(stable) == len(names):
            style, color, label = "-", "k", f"eps = 0, stable{every}"
        elif not stable:
            style, color, label = "--", "k", f"eps = 0, unstable{every}"
        else:
            style, color, label = "-.", colors[stable[0]], f"eps = 0, stable in the {' and '.join(stable)} theory only"
        ax.plot([a, b], [0.0, 0.0], style, color=color, lw=1.2, label=None if label in seen else label)
        seen.add(label)


def bifurcation_figure(full, simplified, leading_order, critical, *, title="", simplified_branch=None):
    """eps against h. ``full``, ``simplified``: tables of
    :func:`reduced.theory.bifurcation.bifurcation_diagram`; ``leading_order``: table h, eps of
    sqrt(3(mu-4)/16); ``critical``: {theory: h_c}; ``simplified_branch``: optionally the
    simplified theory's stable eps* > 0 densely (table h, eps), drawn instead of its
    tabulated asymmetric states. The symmetric state eps = 0, common to both theories,
    is drawn once (:func:`symmetric_state`)."""
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    colors = {"full": "C0", "simplified": "C2"}
    h_range = (min(full.h.min(), simplified.h.min()), max(full.h.max(), simplified.h.max()))
    symmetric_state(ax, {"full": full, "simplified": simplified}, colors, critical, h_range)
    labelled = set()
    for df, name, label, lw in ((full, "full", "full theory", 2.4),
                                (simplified, "simplified", "simplified, exact roots", 1.2)):
        if name == "simplified" and simplified_branch is not None:
            for sign in (1.0, -1.0):
                ax.plot(simplified_branch.h, sign * simplified_branch.eps, "-", color=colors[name], lw=lw,
                        label="simplified, exact root (stable)" if sign > 0 else None)
            continue
        asym = df[df.branch == "asymmetric"]
        for sign, grp in asym.groupby(np.sign(asym.eps)):
            grp = grp.sort_values("h")
            for stable, style in ((True, "-"), (False, "--")):
                y = np.where(grp.stable == stable, grp.eps, np.nan)
                if np.isnan(y).all():
                    continue
                key = (name, stable)
                ax.plot(grp.h, y, style, color=colors[name], lw=lw,
                        label=None if key in labelled else f"{label} ({'stable' if stable else 'unstable'})")
                labelled.add(key)
    ax.plot(leading_order.h, leading_order.eps, ":", color="C3", label="leading order sqrt(3(mu-4)/16)")
    ax.plot(leading_order.h, -leading_order.eps, ":", color="C3")
    for theory, h_c in critical.items():
        ax.axvline(h_c, color=colors.get(theory, "k"), lw=0.6, ls=":")
        ax.annotate(f"h_c {theory}", (h_c, -0.53), rotation=90, fontsize=6, va="bottom", ha="right",
                    color=colors.get(theory, "k"))
    ax.set_xlabel("slit height h  [L]")
    ax.set_ylabel("eps = n_left/N - 1/2")
    ax.set_ylim(-0.55, 0.55)
    ax.legend(loc="upper left", fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    return fig
