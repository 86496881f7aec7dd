"""Stages and outputs of the hydrodynamic theory: profiles (paper Fig. 2) and the
bifurcation diagram (Fig. 3) in the full and the simplified theory."""

import numpy as np
import pandas as pd

from reduced import System
from matplotlib.figure import Figure

from reduced.bifurcation import bifurcation_diagram, critical_height, eps_leading_order
from reduced.hydro import constant_temperature_profile, solve_profile

from ..figures import bifurcation_figure, default_heights, profiles_figure
from ..report import save_figure
from ..stages import output, stage


def system_of(settings):
    return System(**settings.get("system", {}))


def _z(settings, sys_):
    p = settings.get("profile", {})
    return np.linspace(0.0, p.get("z_max", 1.5), p.get("n_z", 151))


def _profile_nbar(settings, sys_):
    return settings.get("profile", {}).get("N", 320) / sys_.W


@stage("profile_full", reads=("system", "profile"))
def _profile_full(settings, deps, ctx):
    s = system_of(settings)
    p = solve_profile(s, _profile_nbar(settings, s))
    z = _z(settings, s)
    table = pd.DataFrame({"z": z, "n": p.n(z), "T": p.T(z)})
    return {"table": table, "T0": p.T0, "T_top": p.T_top, "mass_residual": p.mass_residual,
            "energy_residual": p.energy_residual}


@stage("profile_const", reads=("system", "profile"))
def _profile_const(settings, deps, ctx):
    s = system_of(settings)
    p = constant_temperature_profile(s, _profile_nbar(settings, s))
    z = _z(settings, s)
    return {"table": pd.DataFrame({"z": z, "n": p.n(z), "T": p.T(z)}), "T0": p.T0}


def _heights(settings, s, nbar):
    b = settings.get("bifurcation", {})
    if "h_max" in b:
        return np.linspace(b.get("h_min", 0.0), b["h_max"], b.get("n_h", 41))
    return default_heights(s, nbar, n=b.get("n_h", 41))


def _bif_nbar(settings, s):
    return settings.get("bifurcation", {}).get("N", 360) / s.W


@stage("bifurcation_simplified", reads=("system", "bifurcation"))
def _bif_simplified(settings, deps, ctx):
    s = system_of(settings)
    nbar = _bif_nbar(settings, s)
    # heights from the simplified critical height only: no profile is solved here
    b = settings.get("bifurcation", {})
    hc = s.h_critical_simplified(nbar)
    hs = (np.linspace(b.get("h_min", 0.0), b["h_max"], b.get("n_h", 41)) if "h_max" in b else
          np.unique(np.concatenate([np.linspace(0.3 * hc, 2.5 * hc, b.get("n_h", 41)),
                                    hc * (1 + np.geomspace(1e-5, 0.1, 12))])))
    return {"table": bifurcation_diagram(s, nbar, hs, theory="simplified"),
            "h_c": critical_height(s, nbar, theory="simplified"), "nbar": nbar}


@stage("bifurcation_full", reads=("system", "bifurcation"))
def _bif_full(settings, deps, ctx):
    s = system_of(settings)
    nbar = _bif_nbar(settings, s)
    hs = _heights(settings, s, nbar)
    n_grid = settings.get("bifurcation", {}).get("n_grid", 400)
    return {"table": bifurcation_diagram(s, nbar, hs, theory="full", n_grid=n_grid),
            "h_c": critical_height(s, nbar, theory="full"), "nbar": nbar}


@output("profiles", needs=("profile_full", "profile_const"),
        doc="n(z), T(z) of one column: full theory and constant T (paper Fig. 2)")
def _write_profiles(values, out, settings):
    s = system_of(settings)
    full, const = values["profile_full"], values["profile_const"]
    table = full["table"].rename(columns={"n": "n_full", "T": "T_full"})
    table["n_const"], table["T_const"] = const["table"]["n"], const["table"]["T"]
    table.to_csv(out / "profiles.csv", index=False)
    z_max = float(table.z.iloc[-1])
    files = ["profiles.csv"] + [p.name for p in save_figure(
        profiles_figure(s, _profile_nbar(settings, s), z_max=z_max), out, "fig2_profiles")]
    text = (f"Column of N = {settings.get('profile', {}).get('N', 320)} discs, width {s.W}: full theory "
            f"T(0) = {full['T0']:.4f}, T_top = {full['T_top']:.4f}; constant T: T_inf = {const['T0']:.4f}. "
            f"Balance residuals: mass {full['mass_residual']:.1e}, energy {full['energy_residual']:.1e}.")
    return files, text


def _critical_text(s, parts):
    return ", ".join(f"{name} h_c = {v['h_c']:.4f} (mu_c = {s.mu(v['h_c'], v['nbar']):.3f})" for name, v in parts)


@output("bifurcation_simplified", needs=("bifurcation_simplified",),
        doc="stationary eps against h, simplified theory (exact roots of eq. dte)")
def _write_bif_simplified(values, out, settings):
    s = system_of(settings)
    v = values["bifurcation_simplified"]
    df = v["table"]
    df.to_csv(out / "bifurcation_simplified.csv", index=False)
    fig = Figure(figsize=(5.0, 3.6), layout="constrained")
    ax = fig.subplots()
    for stable, style in ((True, "-"), (False, "--")):
        for sign in (1, -1, 0):
            g = df[(np.sign(df.eps) == sign) & (df.stable == stable)].sort_values("h")
            ax.plot(g.h, g.eps, style, color="C2", label=("stable" if stable else "unstable") if sign == 1 else None)
    mu = df.mu.to_numpy()
    up = mu > 4
    ax.plot(df.h[up], eps_leading_order(mu[up]), ":", color="C3", label="leading order sqrt(3(mu-4)/16)")
    ax.axvline(v["h_c"], color="k", lw=0.6)
    ax.set_xlabel("h")
    ax.set_ylabel("eps")
    ax.set_ylim(-0.55, 0.55)
    ax.legend(fontsize=7)
    files = ["bifurcation_simplified.csv"] + [p.name for p in save_figure(fig, out, "bifurcation_simplified")]
    return files, f"Nbar = {v['nbar']:g}. Critical height: " + _critical_text(s, [("simplified", v)]) + "."


@output("bifurcation", needs=("bifurcation_full", "bifurcation_simplified"),
        doc="stationary eps against h, full and simplified theory, with critical heights (paper Fig. 3)")
def _write_bifurcation(values, out, settings):
    s = system_of(settings)
    full, simp = values["bifurcation_full"], values["bifurcation_simplified"]
    table = pd.concat([full["table"], simp["table"]], ignore_index=True)
    table.to_csv(out / "bifurcation.csv", index=False)
    crit = pd.DataFrame({"theory": ["full", "simplified"], "h_c": [full["h_c"], simp["h_c"]]})
    crit["mu_c"] = [s.mu(h, full["nbar"]) for h in crit.h_c]
    crit.to_csv(out / "critical.csv", index=False)
    fig = bifurcation_figure(s, full["nbar"], np.unique(full["table"].h), full=full["table"], simplified=simp["table"])
    files = ["bifurcation.csv", "critical.csv"] + [p.name for p in save_figure(fig, out, "fig3_bifurcation")]
    text = (f"Nbar = {full['nbar']:g}. Critical heights: " + _critical_text(s, [("full", full), ("simplified", simp)])
            + f". Largest flux-balance residual |ln F_l - ln F_r|: {table.residual.max():.1e}.")
    return files, text
