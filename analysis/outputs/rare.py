"""Outputs of the rare-switching scene: forward flux sampling against the exact chain and
Fokker-Planck values with its error against run time, and the disc-simulation estimate."""

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from ..stages import output


def _figure(tab, wp):
    fig = Figure(figsize=(12.0, 3.6), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for (model, dyn), g in tab.groupby(["model", "dynamics"]):
        ref = g.log10_mfpt_exact_chain if dyn == "chain" else g.log10_mfpt_exact_fp
        a.plot(ref, g.z, "o" if dyn == "chain" else "s", ms=4, label=f"{model}, {dyn}")
    for y in (-3, 3):
        a.axhline(y, color="0.6", lw=0.8, ls=":")
    a.axhline(0.0, color="0.5", lw=0.8)
    a.set_xlabel("log10 exact MFPT (chain; Fokker-Planck for Langevin)")
    a.set_ylabel("z = (T / T_exact - 1) / SE")
    a.legend(fontsize=7)
    ch = tab[tab.dynamics == "chain"].sort_values("log10_mfpt_exact_chain")
    b.plot(ch.log10_mfpt_exact_chain, ch.log10_mfpt - ch.log10_mfpt_exact_chain, "o", ms=4, label="FFS, chain")
    b.plot(ch.log10_mfpt_exact_chain, ch.log10_mfpt_exact_fp - ch.log10_mfpt_exact_chain, "k+", ms=7,
           label="Fokker-Planck (exact)")
    lv = tab[tab.dynamics == "langevin"]
    b.plot(lv.log10_mfpt_exact_chain, lv.log10_mfpt - lv.log10_mfpt_exact_chain, "s", mfc="none", ms=6, label="FFS, Langevin")
    b.axhline(0.0, color="0.5", lw=0.8)
    b.set_xlabel("log10 exact chain MFPT")
    b.set_ylabel("log10 (T / T_chain)")
    b.legend(fontsize=7)
    t = wp["table"]
    for k, g in t.groupby("method"):
        g = g[np.isfinite(g.mfpt)].sort_values("cpu_time")
        line, = c.loglog(g.cpu_time, g.rel_error, "o", label=f"{k}: |error|")
        c.loglog(g.cpu_time, g.rel_se, "--", color=line.get_color(), label=f"{k}: reported SE")
    c.xaxis.set_minor_formatter(NullFormatter())
    c.yaxis.set_minor_formatter(NullFormatter())
    c.set_xlabel("CPU time  [s]")
    c.set_ylabel("relative error of the MFPT")
    c.set_title(f"simplified N = {wp['N']}, mu = {wp['mu']:g}: T = {wp['mfpt_exact']:.3g}", fontsize=9)
    c.legend(fontsize=7)
    return fig


@output("rare_switching", needs=("rare_mfpt", "rare_error_vs_time"),
        doc="splitting (FFS) mean first-passage times against the exact chain and Fokker-Planck values, "
            "and error against run time beside brute-force SSA")
def _write_rare(values, out, settings):
    tab = values["rare_mfpt"]
    wp = values["rare_error_vs_time"]
    out.table(tab, "rare_mfpt.csv")
    out.table(wp["table"], "rare_error_vs_time.csv")
    out.figure(_figure(tab, wp), "rare_switching")
    ch = tab[tab.dynamics == "chain"]
    lv = tab[tab.dynamics == "langevin"]
    text = (f"Forward flux sampling of the chain at {len(ch)} state points, exact MFPT from "
            f"1e{ch.log10_mfpt_exact_chain.min():.1f} to 1e{ch.log10_mfpt_exact_chain.max():.1f}: largest |z| = "
            f"{np.nanmax(np.abs(ch.z)):.2f} (z = (T/T_exact - 1)/SE), relative SE "
            f"{ch.rel_se.min():.3f}-{ch.rel_se.max():.3f}, CPU {ch.cpu_time.sum():.1f} s in all "
            f"(largest {ch.cpu_time.max():.1f} s).")
    gap = ch.log10_mfpt_exact_fp - ch.log10_mfpt_exact_chain
    if len(lv):
        text += (f" Langevin equation (weak order 2) at {len(lv)} points against its Fokker-Planck value: largest "
                 f"|z| = {np.nanmax(np.abs(lv.z)):.2f}.")
    text += (f" The exact Fokker-Planck MFPT differs from the chain's by {gap.max():+.1f} to {gap.min():+.1f} "
             f"decades over the grid (the Langevin equation's wrong barrier; docs/physics.md, 'Switching').")
    t = wp["table"]
    text += (f" Error against run time at N = {wp['N']}, mu = {wp['mu']:g} (T = {wp['mfpt_exact']:.3g}): "
             + "; ".join(f"{k} best {g.rel_error.min():.3f} in {g.loc[g.rel_error.idxmin(), 'cpu_time']:.2f} s"
                         for k, g in t[np.isfinite(t.mfpt)].groupby("method")) + ".")
    return text


@output("rare_particles", needs=("rare_particles",),
        doc="splitting on the event-driven disc simulation near the transition, against the hopping chain "
            "fed by the flux measured in the same simulation")
def _write_rare_particles(values, out, settings):
    v = values["rare_particles"]
    if v is None:
        return "Disabled (rare_particles.enabled = false)."
    f = v["ffs"]
    rows = [{"estimate": "FFS on the disc simulation", "mfpt": f["mfpt"], "stderr": f["stderr"], "cpu_time": f["cpu_time"]},
            {"estimate": "direct disc simulation", "mfpt": v["direct_mfpt"], "stderr": v["direct_stderr"],
             "cpu_time": v["direct_cpu"]},
            {"estimate": "exact chain, measured flux", "mfpt": v["mfpt_chain_measured"], "stderr": math.nan, "cpu_time": math.nan},
            {"estimate": "exact chain, hydrodynamic flux", "mfpt": v["mfpt_chain_hydro"], "stderr": math.nan, "cpu_time": math.nan}]
    wnd = v.get("windowed")
    if wnd is not None and len(wnd):
        here = wnd.iloc[0]
        rows.append({"estimate": "exact chain, windowed disc rates", "mfpt": 10.0 ** here.log10_mfpt, "stderr": math.nan,
                     "cpu_time": here.cpu_time})
        out.table(wnd, "rare_particles_windowed.csv")
    out.table(pd.DataFrame(rows), "rare_particles.csv")
    out.table(v["measured"], "rare_particles_flux.csv")
    N = v["N"]
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    m = v["measured"]
    a.errorbar(m.N_side, m.F, yerr=m.F_err, fmt=".", ms=3, label="measured (disc simulation)")
    n = np.arange(N + 1)
    a.semilogy(n[1:], np.exp(v["hydro_logF"][1:]), "k-", lw=0.8, label="hydrodynamic theory")
    a.set_xlabel("N_side (discs on the emitting side)")
    a.set_ylabel("slit flux F  [discs per (L/g)^1/2]")
    a.legend(fontsize=7)
    b.bar(n / N - 0.5, v["hist"] / v["hist"].sum(), width=1.0 / N)
    for k in (v["nA"], v["nB"]):
        b.axvline(k / N - 0.5, color="r", lw=0.8)
    b.set_xlabel("eps = n_left/N - 1/2")
    b.set_ylabel("fraction of samples")
    b.set_title(f"N = {N}, W = {v['W']}, h = {v['h']}: A, B at n = {v['nA']}, {v['nB']}", fontsize=9)
    out.figure(fig, "rare_particles")
    d = (f"{v['direct_mfpt']:.4g} +- {v['direct_stderr']:.2g} from {v['direct_passages']} passages"
         if v["direct_mfpt"] is not None else f"not measurable ({v['direct_passages']} passages in t = {v['direct_time']:g})")
    if v["direct_mfpt"] is not None:
        gap = f["mfpt"] - v["direct_mfpt"]
        err = math.hypot(f["stderr"], v["direct_stderr"])
        d += f"; FFS minus direct = {gap:.3g} +- {err:.2g} ({gap / err:+.1f} SE)"
    text = (f"N = {N} discs, W = {v['W']}, h = {v['h']} (simplified mu = {v['mu']:.2f}); first passage from n = {v['nA']} "
            f"to n = {v['nB']} (the hydrodynamic eps* = {v['eps_star_hydro']:.3f}). FFS on the disc simulation: "
            f"{f['mfpt']:.4g} +- {f['stderr']:.2g} ({f['replicas']} replicas, {f['trajectories']} trials, "
            f"{f['pairs']:.3g} pair collisions, {f['cpu_time']:.0f} s CPU; interfaces at n = "
            f"{', '.join(str(int(x)) for x in f['interfaces'])}). Direct disc simulation: {d} "
            f"({v['direct_cpu']:.0f} s CPU). Exact chain with the flux measured in the direct run: "
            f"{v['mfpt_chain_measured']:.4g}; with the hydrodynamic flux: {v['mfpt_chain_hydro']:.4g}. "
            f"The two simulation estimates measure the same engine; the chains are Markov in n, which the "
            f"disc system is not (its occupation histogram here has a central hump besides the two states, "
            f"and quick back-and-forth recrossings of the slit inflate the measured F), so their distance "
            f"from the simulation is the reduced model's error. Branching perturbs velocities by a relative "
            f"1e-9 at constant energy; siblings decorrelate within ~2 time units (particles/splitting.py).")
    if wnd is not None and len(wnd):
        here = wnd.iloc[0]
        text += (f" Exact chain with windowed disc rates (rates measured in other runs, held in windows of n_left): "
                 f"{10.0 ** here.log10_mfpt:.4g} ({here.cpu_time:.0f} s CPU of windowed runs). Where neither direct "
                 "runs nor FFS on the discs reach, at the same Nbar and h: " + "; ".join(
                     f"N = {int(r.N)}: 1e{r.log10_mfpt:.2f} from n = {int(r.nA)} to {int(r.nB)}" if np.isfinite(r.log10_mfpt)
                     else f"N = {int(r.N)}: {r.note}" for r in wnd.iloc[1:].itertuples()) + " (rare_particles_windowed.csv).")
    return text
