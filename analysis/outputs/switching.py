"""Output of the switching scene: mean first-passage times against N from the exact chain,
Fokker-Planck, Kramers, WKB and simulations, and how much the Langevin equation misses.
The columns of its tables, with the thresholds of every MFPT, are described in
``analysis.studies.switching``; ``switching_survival.csv``: ``t`` (sorted residence times of
the largest Gillespie sample), ``survival`` P(T > t), ``exponential`` exp(-t / mfpt_exact)."""

import math

from matplotlib.figure import Figure
import numpy as np
import pandas as pd

from reduced.core.switching import survival_function

from ..stages import output


@output("switching", needs=("switching_exact", "switching_sim", "switching_growth"),
        doc="mean first-passage times between the states: exact chain, Fokker-Planck, Kramers, WKB, simulations")
def _write_switching(values, out, settings):
    ex = values["switching_exact"]
    sim, res = values["switching_sim"]["table"], values["switching_sim"]["residences"]
    growth = values["switching_growth"]
    for df, name in ((ex, "switching_exact.csv"), (sim, "switching_sim.csv"), (growth, "switching_miss_growth.csv")):
        out.table(df, name)

    fig = Figure(figsize=(11.0, 3.8), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for mu, g in ex.groupby("mu"):
        (line,) = a.semilogy(g.N, np.exp(g.log_mfpt_chain), lw=1.4, label=f"mu = {mu:g} chain")
        col = line.get_color()
        a.semilogy(g.N, np.exp(g.log_mfpt_fp), "--", color=col, lw=1.0)
        a.semilogy(g.N, np.exp(g.log_mfpt_kramers), ":", color=col, lw=1.0)
        a.semilogy(g.N, np.exp(g.log_mfpt_wkb), "-.", color=col, lw=1.0)
        s = sim[sim.mu == mu]
        for meth, mk in (("gillespie", "o"), ("langevin-weak2", "s")):
            q = s[s.method == meth]
            a.errorbar(q.N, q.mfpt, yerr=q.mfpt_se, fmt=mk, mfc="none", color=col, ms=4, lw=0.8)
        b.semilogy(g.N, np.exp(g.log_miss), "o-", color=col, ms=3, label=f"mu = {mu:g}")
    a.set_xlabel("N (discs)")
    a.set_ylabel("MFPT between +-eps_in  [1/F0]")
    a.set_title("exact MFPTs and simulations")
    from matplotlib.lines import Line2D
    proxies = [Line2D([], [], color="0.3", ls=ls, marker=mk, mfc="none", label=lab) for ls, mk, lab in
               (("-", "", "exact chain"), ("--", "", "Fokker-Planck"), (":", "", "Kramers"), ("-.", "", "WKB"),
                ("", "o", "Gillespie (SE)"), ("", "s", "Langevin weak2 (SE)"))]
    colours = [Line2D([], [], color=f"C{k}", lw=3, label=f"mu = {mu:g}") for k, mu in enumerate(sorted(ex.mu.unique()))]
    a.legend(handles=colours + proxies, loc="upper left", fontsize=6)
    b.set_xlabel("N (discs)")
    b.set_ylabel("T_chain / T_FP")
    b.set_title("how much the Langevin equation misses")
    b.legend(loc="upper left")
    if res:
        key = max((k for k in res if k[2] == "gillespie"), key=lambda k: res[k].size, default=next(iter(res)))
        times = res[key]
        t, S = survival_function(times)
        row = sim[(sim.N == key[0]) & (sim.mu == key[1]) & (sim.method == key[2])].iloc[0]
        c.semilogy(t, S, ".", ms=2, label=f"{key[2]}, N = {key[0]}, mu = {key[1]:g} ({times.size} residences)")
        tt = np.linspace(0, t.max(), 100)
        c.semilogy(tt, np.exp(-tt / row.mfpt_exact), "k-", lw=1, label="exp(-t / exact MFPT)")
        c.set_ylim(max(0.5 / times.size, 1e-4), 1.1)
        c.set_xlabel("residence time  [1/F0]")
        c.set_ylabel("P(T > t)")
        c.legend(fontsize=7)
        out.table(pd.DataFrame({"t": t, "survival": S, "exponential": np.exp(-t / row.mfpt_exact)}),
                  "switching_survival.csv")
    out.figure(fig, "switching")

    lines = [f"Mean first-passage time between the hysteresis thresholds +-eps_in (half way to the stable "
             f"states) for N in {sorted(map(int, ex.N.unique()))} and mu in {sorted(map(float, ex.mu.unique()))} (`switching_exact.csv`, "
             "logs: the times overflow quickly)."]
    if len(sim):
        zs = {m: sim[sim.method == m].z.abs() for m in ("gillespie", "langevin-weak2")}
        lines.append(f"Simulated where >= {settings['switching']['min_switches']} switches fit the budget "
                     f"({len(sim)} estimates, N up to {sim.N.max()}). |estimate - exact| / SE: Gillespie against the "
                     f"chain median {zs['gillespie'].median():.2f}, max {zs['gillespie'].max():.2f}; Langevin against "
                     f"the Fokker-Planck MFPT median {zs['langevin-weak2'].median():.2f}, max "
                     f"{zs['langevin-weak2'].max():.2f}. The Langevin passage times carry the O(dt^1/2) bias of "
                     "discretely monitored thresholds and reflected walls, largest at small N near mu = 4 where "
                     "a few steps' noise spans the distance between threshold, saddle and wall (dt = "
                     f"{settings['switching']['dt_relax']:g} relaxation times here). Kolmogorov-Smirnov "
                     f"against exp(-t/T_exact): smallest p-value {sim.ks_pvalue.min():.3g} (the residence time "
                     "includes a relaxation into the well, so the law is exponential only for rare switching).")
    for r in growth.itertuples():
        lines.append(f"- mu = {r.mu:g}: the Langevin equation underestimates the MFPT by a factor "
                     f"{r.miss_at_largest_N:.3g} at N = {r.largest_N}; ln(T_chain/T_FP) grows with slope "
                     f"{r.slope:.4g} per disc, against dS - dS_FP = {r.dS_minus_dS_fp:.4g} predicted.")
    last = ex.groupby("mu").tail(1)
    kw = ", ".join(f"mu = {r.mu:g}: Kramers/FP = {math.exp(r.log_mfpt_kramers - r.log_mfpt_fp):.3f}, "
                   f"WKB/chain = {math.exp(r.log_mfpt_wkb - r.log_mfpt_chain):.3f}" for r in last.itertuples())
    lines.append(f"Asymptotics at the largest N ({kw}): WKB = Kramers x exp(N (dS - dS_FP)), see the module "
                 "docstring.")
    return "\n".join(lines)
