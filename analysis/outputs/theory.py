"""Outputs of the hydrodynamic theory: the profiles (paper Fig. 2) and the bifurcation
diagram (Fig. 3)."""

import pandas as pd
from matplotlib.figure import Figure

from ..figures import bifurcation_figure, profiles_figure, symmetric_state
from ..stages import output
from ..studies.theory import profile_nbar, system_of


@output("profiles", needs=("profile_full", "profile_const"),
        doc="n(z), T(z) of one column: full theory and constant T (paper Fig. 2)")
def _write_profiles(values, out, settings):
    s = system_of(settings)
    full, const = values["profile_full"], values["profile_const"]
    table = full["table"].rename(columns={"n": "n_full", "T": "T_full"})
    table["n_const"], table["T_const"] = const["table"]["n"], const["table"]["T"]
    out.table(table, "profiles.csv")
    nbar = profile_nbar(settings, s)
    out.figure(profiles_figure(full["table"], const["table"], title=f"column profiles, Nbar = {nbar:g}, e = {s.e:g}, "
                               f"r = {s.r:g}, v_b = {s.v_b:g}"), "fig2_profiles")
    return (f"Column of N = {settings['profile']['N']} discs, width {s.W}: full theory "
            f"T(0) = {full['T0']:.4f}, T_top = {full['T_top']:.4f}; constant T: T_inf = {const['T0']:.4f}. "
            f"Balance residuals: mass {full['mass_residual']:.1e}, energy {full['energy_residual']:.1e}.")


def _critical_text(s, parts):
    return ", ".join(f"{name} h_c = {v['h_c']:.4f} (mu_c = {s.mu(v['h_c'], v['nbar']):.3f})" for name, v in parts)


@output("bifurcation_simplified", needs=("bifurcation_simplified",),
        doc="stationary eps against h, simplified theory (exact roots of eq. dte)")
def _write_bif_simplified(values, out, settings):
    s = system_of(settings)
    v = values["bifurcation_simplified"]
    df = v["table"]
    out.table(df, "bifurcation_simplified.csv")
    fig = Figure(figsize=(5.0, 3.6), layout="constrained")
    ax = fig.subplots()
    symmetric_state(ax, {"simplified": df}, {"simplified": "C2"}, {"simplified": v["h_c"]}, (df.h.min(), df.h.max()))
    for sign in (1.0, -1.0):  # the asymmetric states, drawn from the dense exact branch
        ax.plot(v["branch"].h, sign * v["branch"].eps, "-", color="C2", lw=1.6,
                label="eps* != 0, exact root (stable)" if sign > 0 else None)
    lead = v["leading_order"]
    ax.plot(lead.h, lead.eps, ":", color="C3", label="leading order sqrt(3(mu-4)/16)")
    ax.axvline(v["h_c"], color="k", lw=0.6, ls=":")
    ax.annotate("h_c (mu = 4)", (v["h_c"], -0.53), rotation=90, fontsize=6, va="bottom", ha="right")
    ax.set_xlabel("slit height h  [L]")
    ax.set_ylabel("eps = n_left/N - 1/2")
    ax.set_ylim(-0.55, 0.55)
    ax.legend(loc="upper left")
    out.figure(fig, "bifurcation_simplified")
    return f"Nbar = {v['nbar']:g}. Critical height: " + _critical_text(s, [("simplified", v)]) + "."


@output("bifurcation", needs=("bifurcation_full", "bifurcation_simplified"),
        doc="stationary eps against h, full and simplified theory, with critical heights (paper Fig. 3)")
def _write_bifurcation(values, out, settings):
    s = system_of(settings)
    full, simp = values["bifurcation_full"], values["bifurcation_simplified"]
    table = pd.concat([full["table"], simp["table"]], ignore_index=True)
    out.table(table, "bifurcation.csv")
    crit = pd.DataFrame({"theory": ["full", "simplified"], "h_c": [full["h_c"], simp["h_c"]]})
    crit["mu_c"] = [s.mu(h, full["nbar"]) for h in crit.h_c]
    out.table(crit, "critical.csv")
    out.figure(bifurcation_figure(full["table"], simp["table"], simp["leading_order"],
                                  {"full": full["h_c"], "simplified": simp["h_c"]},
                                  title=f"stationary states, Nbar = {full['nbar']:g}",
                                  simplified_branch=simp["branch"]), "fig3_bifurcation")
    return (f"Nbar = {full['nbar']:g}. Critical heights: " + _critical_text(s, [("full", full), ("simplified", simp)])
            + f". Largest flux-balance residual |ln F_l - ln F_r|: {table.residual.max():.1e}.")
