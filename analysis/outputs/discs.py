"""Outputs built on the disc simulation: Fig. 2 (the simulated column beside the theory),
Fig. 3 (eps against h from the theories, the hopping chain and the discs, with a critical
height from each), Fig. 4 (eps(t) of the discs beside the hopping chain and Langevin)
and the three-way cross-check."""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from reduced.exact.critical import BINDER_LIMIT

from ..figures import profiles_figure
from ..stages import output
from ..style import MARKERS, time_label
from ..studies.theory import profile_nbar, system_of


@output("profiles_with_discs", needs=("profile_full", "profile_const", "disc_profile"),
        doc="n(z), T(z): disc simulation against the full theory and constant T (paper Fig. 2)")
def _write_profiles_discs(values, out, settings):
    s = system_of(settings)
    sim = values["disc_profile"]
    tab = sim["table"]
    z = tab.z.to_numpy()
    full, const = values["profile_full"]["table"], values["profile_const"]["table"]
    both = tab.rename(columns={"n": "n_sim", "T": "T_sim"})
    both["n_full"] = np.interp(z, full.z, full.n)
    both["T_full"] = np.interp(z, full.z, full["T"])
    both["n_const"] = np.interp(z, const.z, const.n)
    out.table(both, "profiles_discs.csv")
    nbar = profile_nbar(settings, s)
    z_max = float(full.z.iloc[-1])
    out.figure(profiles_figure(full, const, simulation=tab[(tab.z <= z_max) & (tab.n > 0)],
                               title=f"column profiles, Nbar = {nbar:g}, e = {s.e:g}, r = {s.r:g}, v_b = {s.v_b:g}"),
               "fig2_profiles_discs")
    dz = float(z[1] - z[0])
    mass = float(tab.n.sum() * dz)
    return (f"Simulated column: {sim['pair_collisions']} pair collisions in {sim['cpu_time']:.1f} s CPU "
            f"(seed {sim['seed']}); its density integrates to {mass:.2f} = Nbar {nbar:g} x {sim['captured']:.4f} "
            f"(the fraction inside the binned height).")


@output("fig3", needs=("bifurcation_full", "bifurcation_simplified", "hopping_sweep", "disc_sweep"),
        doc="eps against h: full and simplified theory, hopping model (hydrodynamic rates, exact) and discs (paper Fig. 3)")
def _write_fig3(values, out, settings):
    full, simp = values["bifurcation_full"], values["bifurcation_simplified"]
    hop, disc = values["hopping_sweep"], values["disc_sweep"]
    out.table(hop["table"], "fig3_hopping.csv")
    dt = disc["table"]
    out.table(dt, "fig3_discs.csv")
    crit = pd.DataFrame({"source": ["full theory", "simplified theory", "hopping model (exact, Binder)",
                                    "disc simulation (Binder)"],
                         "h_c": [full["h_c"], simp["h_c"], hop["h_c"], disc["h_c"]]})
    out.table(crit, "fig3_critical.csv")
    fig = Figure(figsize=(5.8, 4.2), layout="constrained")
    ax = fig.subplots()
    for df, color, ls, name in ((full["table"], "C0", "-", "full theory"), (simp["table"], "C2", ":", "simplified theory")):
        st = df[(df.eps >= 0) & df.stable].sort_values("h")
        ax.plot(st.h, st.eps, ls, color=color, label=f"{name}: stable eps* >= 0")
    ht = hop["table"]
    ax.plot(ht.h, ht.mean_abs, "--", color="C1", label=f"hopping chain (hydrodynamic rates), exact <|eps|>")
    ax.errorbar(dt.h, dt.mean_abs, yerr=2 * dt.mean_abs_se, fmt="o", color="k", ms=4, capsize=2,
                label=f"discs, time-averaged |eps| (2 SE), N = {disc['N']}")
    for h_c, color in ((full["h_c"], "C0"), (simp["h_c"], "C2"), (hop["h_c"], "C1"), (disc["h_c"], "k")):
        if np.isfinite(h_c):
            ax.axvline(h_c, color=color, lw=0.6, ls=":")
    ax.set_xlabel("slit height h  [L]")
    ax.set_ylabel("<|eps|>")
    ax.set_xlim(min(ht.h.min(), dt.h.min()), max(ht.h.max(), dt.h.max()))
    ax.set_ylim(0.0, 0.52)
    ax.legend(loc="upper left")
    ax.set_title("asymmetry against slit height; dotted: critical heights")
    out.figure(fig, "fig3_eps_vs_h")
    return ("Critical heights: " + "; ".join(f"{r.source}: {r.h_c:.4f}" for r in crit.itertuples()) +
            f". Disc runs: {int(dt.pair_collisions.sum())} pair collisions in {dt.cpu_time.sum():.1f} s CPU "
            f"(seed {disc['seed']}). The finite-N heights use the Binder cumulant crossing U* = {BINDER_LIMIT:.4f}.")


@output("fig4", needs=("fig4_runs",),
        doc="eps(t) of the discs beside hopping-model and Langevin trajectories (paper Fig. 4)")
def _write_fig4(values, out, settings):
    v = values["fig4_runs"]
    rows = [(name, t, e) for name, (t, e) in v["trajectories"].items()]
    out.table(pd.concat([pd.DataFrame({"source": name, "t": t, "eps": e}) for name, t, e in rows], ignore_index=True),
              "fig4_eps.csv")
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for k, (ax, (name, t, e)) in enumerate(zip(axes, rows)):
        ax.plot(t, e, lw=0.6, color=f"C{k}")
        ax.set_ylabel("eps")
        ax.set_ylim(-0.5, 0.5)
        ax.set_title(name)
    axes[-1].set_xlabel(time_label())
    out.figure(fig, "fig4_eps_t")
    return (f"N = {v['N']} discs at h = {v['h']} in compartments of width W = {v['W']}: the paper lowers N "
            f"for this figure; keeping Nbar = N/W = {v['N'] / v['W']:g} keeps mu = {v['mu']:.3f} and the "
            f"flux per disc of Fig. 3 while the fluctuations grow as N^(-1/2). Within-state std of eps over the "
            f"second half: " + ", ".join(f"{k} {x:.4f}" for k, x in v["late_std"].items()) +
            f"; exact chain {v['exact_std']:.4f}, linear noise {v['lna_std']:.4f}, paper's formula "
            f"[4N(mu-4)]^(-1/2) = {v['paper_std']:.4f}, the same with the full theory's mu_c = {v['mu_c']:.3f} in "
            f"place of 4: {v['shifted_std']:.4f}.")


@output("crosscheck", needs=("crosscheck",),
        doc="discs against the hopping model (hydrodynamic and measured flux) and the Langevin equation")
def _write_crosscheck(values, out, settings):
    df = values["crosscheck"]
    out.table(df, "crosscheck.csv")
    parts = []
    for m, g in df.groupby("model", sort=False):
        ok = int(np.sum((np.abs(g.z_mean_abs) < 3) & (np.abs(g.z_std) < 3)))
        parts.append(f"{m}: within 3 SE in both <|eps|> and the std at {ok} of {len(g)} heights "
                     f"(max |z| {g.z_mean_abs.abs().max():.1f} and {g.z_std.abs().max():.1f})")
    meas = df[df.model.str.startswith("hopping, measured")]
    text = ("Differences disc - model in units of the disc estimate's standard error (batch means), "
            "one row per height and model in crosscheck.csv. " + "; ".join(parts) + ". The hydrodynamic "
            "flux carries the error of the column theory, the Langevin equation adds the diffusion "
            "approximation. For the chain fed by the flux measured in the same runs, agreement in the static "
            "moments is nearly an identity (the occupation times of any birth-death path satisfy detailed "
            "balance with its own jump rates), so the test of the Markov assumption (uncorrelated slit "
            "passages) is dynamic: the integrated autocorrelation time of eps in the runs over the chain's "
            "exact one is " + ", ".join(f"{r.tau_ratio:.2f} +- {r.tau_ratio * r.tau_ratio_rel_se:.2f} "
                                          f"(h = {r.h:g})" for r in meas.itertuples()) + ".")
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    first = df.drop_duplicates("h")
    a.errorbar(first.h, first.disc_mean_abs, yerr=2 * first.disc_mean_abs_se, fmt="ko", ms=4, capsize=2,
               label="discs (2 SE)")
    for k, (m, g) in enumerate(df.groupby("model", sort=False)):
        a.plot(g.h, g.model_mean_abs, MARKERS[k + 1] + "--", color=f"C{k}", ms=4, label=m)
        if np.isfinite(g.tau_ratio).any():
            b.errorbar(g.h, g.tau_ratio, yerr=g.tau_ratio * g.tau_ratio_rel_se, fmt="o", color=f"C{k}",
                       capsize=2, label=m)
    b.axhline(1.0, color="k", lw=0.6)
    a.set_xlabel("slit height h  [L]")
    a.set_ylabel("<|eps|>")
    a.set_title("time-averaged asymmetry")
    a.legend(loc="best", fontsize=6)
    b.set_xlabel("slit height h  [L]")
    b.set_ylabel("tau_int(discs) / tau_int(model)")
    b.set_title("integrated autocorrelation time, ratio")
    b.legend(loc="best", fontsize=6)
    out.figure(fig, "crosscheck")
    return text
