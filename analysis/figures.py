"""Figures of the theory, as functions returning matplotlib Figures (no pyplot state).

- :func:`profiles_figure`: the analogue of the paper's Fig. 2, n(z) and T(z) of one
  column from the full theory and the constant-temperature solution (eq. const);
- :func:`bifurcation_figure`: the analogue of Fig. 3, eps against h from the full theory,
  the simplified theory's exact roots and its leading order, stable branches solid and
  unstable ones dashed.
"""

import numpy as np
from matplotlib.figure import Figure

from reduced.bifurcation import bifurcation_diagram, critical_height, eps_leading_order
from reduced.hydro import constant_temperature_profile, solve_profile


def profiles_figure(system, nbar, *, z_max=None, simulation=None):
    """n(z) and T(z) of a column of ``nbar`` discs per unit width (paper Fig. 2: N = 320,
    W = 1.6, so nbar = 200).

    Parameters
    ----------
    simulation : pandas.DataFrame, optional
        Measured profile with columns ``z, n, T`` to draw beside the theory.
    """
    full = solve_profile(system, nbar)
    const = constant_temperature_profile(system, nbar)
    if z_max is None:
        z_max = 8.0 * full.T0 / system.g
    z = np.linspace(0.0, z_max, 400)
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    ax_n, ax_T = fig.subplots(1, 2)
    for ax, f_full, f_const, label in ((ax_n, full.n, const.n, "n(z)"), (ax_T, full.T, const.T, "T(z)")):
        ax.plot(z, f_full(z), "-", color="C0", label="full theory (eqs. equ-bound)")
        ax.plot(z, f_const(z), "--", color="C1", label="constant T (eq. const)")
        if simulation is not None:
            col = label[0]
            ax.plot(simulation["z"], simulation[col], "o", ms=3, color="k", label="simulation")
        ax.set_xlabel("z")
        ax.set_ylabel(label)
    ax_n.legend(fontsize=8)
    fig.suptitle(f"column profiles, Nbar = {nbar:g}, e = {system.e:g}, r = {system.r:g}, "
                 f"v_b = {system.v_b:g}", fontsize=10)
    return fig


def default_heights(system, nbar, n=60):
    """Slit heights for a bifurcation diagram: even spacing plus points crowding in on
    each critical height, where the branches rise like sqrt(h - h_c)."""
    h_s = system.h_critical_simplified(nbar)
    h_f = critical_height(system, nbar, theory="full")
    near = np.concatenate([hc * (1.0 + np.geomspace(1e-5, 0.1, 12)) for hc in (h_s, h_f)])
    return np.unique(np.concatenate([np.linspace(0.3 * h_s, 2.5 * h_s, n), near]))


def bifurcation_figure(system, nbar, hs=None, *, full=None, simplified=None):
    """eps against h (paper Fig. 3: Nbar = 225). ``full`` and ``simplified`` may be
    precomputed :func:`reduced.bifurcation.bifurcation_diagram` tables."""
    if hs is None:
        hs = default_heights(system, nbar)
    if full is None:
        full = bifurcation_diagram(system, nbar, hs, theory="full")
    if simplified is None:
        simplified = bifurcation_diagram(system, nbar, hs, theory="simplified")
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    ax = fig.subplots()
    for df, color, name, lw in ((full, "C0", "full theory", 2.4), (simplified, "C2", "simplified, exact roots", 1.2)):
        for (branch, sign), grp in df.assign(sign=np.sign(df.eps)).groupby(["branch", "sign"]):
            grp = grp.sort_values("h")
            for stable, style in ((True, "-"), (False, "--")):
                y = np.where(grp.stable == stable, grp.eps, np.nan)
                lab = f"{name} ({'stable' if stable else 'unstable'})" if (branch, sign) == ("symmetric", 0) else None
                ax.plot(grp.h, y, style, color=color, lw=lw, label=lab)
    h_fine = np.linspace(min(hs), max(hs), 400)
    mu = np.array([system.mu(h, nbar) for h in h_fine])
    sel = mu >= 4
    lead = eps_leading_order(mu[sel])
    ax.plot(h_fine[sel], lead, ":", color="C3", label="leading order sqrt(3(mu-4)/16)")
    ax.plot(h_fine[sel], -lead, ":", color="C3")
    for theory, color in (("full", "C0"), ("simplified", "C2")):
        ax.axvline(critical_height(system, nbar, theory=theory), color=color, lw=0.6, alpha=0.6)
    ax.set_xlabel("h")
    ax.set_ylabel("eps = N_l/N - 1/2")
    ax.set_ylim(-0.55, 0.55)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"stationary states, Nbar = {nbar:g}", fontsize=10)
    return fig
