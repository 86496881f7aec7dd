"""Figures drawn from what the stages computed (no physics here), as functions that
return matplotlib Figures (no pyplot state).

- :func:`profiles_figure`: the analogue of the paper's Fig. 2, n(z) and T(z) of one
  column from the full theory and the constant-temperature solution (eq. const), and
  optionally a simulated column;
- :func:`bifurcation_figure`: the analogue of Fig. 3, eps against h from the full theory,
  the simplified theory's exact roots and its leading order, stable branches solid and
  unstable ones dashed, with the critical heights.
"""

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


def bifurcation_figure(full, simplified, leading_order, critical, *, title=""):
    """eps against h. ``full``, ``simplified``: tables of
    :func:`reduced.theory.bifurcation.bifurcation_diagram`; ``leading_order``: table h, eps of
    sqrt(3(mu-4)/16); ``critical``: {theory: h_c}."""
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    colors = {"full": "C0", "simplified": "C2"}
    for df, name, label, lw in ((full, "full", "full theory", 2.4),
                                (simplified, "simplified", "simplified, exact roots", 1.2)):
        for (branch, sign), grp in df.assign(sign=np.sign(df.eps)).groupby(["branch", "sign"]):
            grp = grp.sort_values("h")
            for stable, style in ((True, "-"), (False, "--")):
                y = np.where(grp.stable == stable, grp.eps, np.nan)
                lab = f"{label} ({'stable' if stable else 'unstable'})" if (branch, sign) == ("symmetric", 0) else None
                ax.plot(grp.h, y, style, color=colors[name], lw=lw, label=lab)
    ax.plot(leading_order.h, leading_order.eps, ":", color="C3", label="leading order sqrt(3(mu-4)/16)")
    ax.plot(leading_order.h, -leading_order.eps, ":", color="C3")
    for theory, h_c in critical.items():
        ax.axvline(h_c, color=colors.get(theory, "k"), lw=0.6, ls=":")
        ax.annotate(f"h_c {theory}", (h_c, -0.53), rotation=90, fontsize=6, va="bottom", ha="right",
                    color=colors.get(theory, "k"))
    ax.set_xlabel("slit height h  [L]")
    ax.set_ylabel("eps = n_left/N - 1/2")
    ax.set_ylim(-0.55, 0.55)
    ax.legend(loc="upper left")
    if title:
        ax.set_title(title, fontsize=10)
    return fig
