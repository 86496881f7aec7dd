"""Output of the memory of slit passages (rare-switching scene): the discs' MFPT, tau_int
and R(dt) against the chain with their own rates and the lag-time models."""

from matplotlib.figure import Figure

from reduced.core.estimators import LAG_TIMES

from ..stages import output

R_COLUMNS = [f"R_{t:g}" for t in LAG_TIMES]


def _figure(tab):
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    d = tab[tab.source == "discs direct"].iloc[0]
    c = tab[tab.source == "chain (disc rates)"].iloc[0]
    a.axhspan(d.mfpt - d.mfpt_se, d.mfpt + d.mfpt_se, color="0.8", label="discs direct (+- SE)")
    a.axhline(c.mfpt, color="k", ls="--", lw=0.8, label="chain (disc rates)")
    for (name, g), mark in zip(tab[tab.source.str.startswith("memory")].groupby("source"), "os^v"):
        a.errorbar(g.tau, g.mfpt, yerr=g.mfpt_se, fmt=mark, ms=4, label=name)
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("lag time tau of the model")
    a.set_ylabel("MFPT between the thresholds")
    a.legend(fontsize=7)
    b.plot(LAG_TIMES, d[R_COLUMNS].to_numpy(float), "ko", ms=4, label="discs direct")  # SE below the markers
    b.plot(LAG_TIMES, c[R_COLUMNS].to_numpy(float), "k--", lw=0.8, label="chain (disc rates)")
    for _, r in tab[tab.source == "memory: lag-time MSM"].iterrows():
        b.plot(LAG_TIMES, r[R_COLUMNS].to_numpy(float), ".-", lw=0.6, label=f"lag-time MSM, tau = {r.tau:g}")
    b.set_xscale("log")
    b.set_xlabel("dt")
    b.set_ylabel("R(dt) = Var[n(t + dt) - n(t)] / (nu dt)")
    b.legend(fontsize=6)
    return fig


@output("memory_switching", needs=("memory_switching",),
        doc="the discs' switching against the chain with their own passage rates and against lag-time Markov "
            "models fitted on separate runs (memory_switching.csv)")
def _write_memory_switching(values, out, settings):
    v = values["memory_switching"]
    if v is None:
        return "Disabled (memory_switching.enabled = false)."
    tab = v["table"]
    out.table(tab, "memory_switching.csv")
    out.figure(_figure(tab), "memory_switching")
    d = tab[tab.source == "discs direct"].iloc[0]
    c = tab[tab.source == "chain (disc rates)"].iloc[0]
    f = v["fit_direct"]
    text = (f"N = {int(d.N)}, W = {d.W:g}, h = {d.h:g}: the discs switch in {d.mfpt:.4g} +- {d.mfpt_se:.2g} "
            f"({int(d['count'])} residences, {v['cpu_direct']:.0f} s CPU), tau_int = {d.tau_int:.4g} +- "
            f"{d.tau_int_se:.2g}, R(2, 8, 32, 128) = " + ", ".join(f"{x:.3f}" for x in d[R_COLUMNS]) +
            f"; the chain with their own passage rates in {c.mfpt:.4g} ({d.mfpt / c.mfpt:.2f} times faster), "
            f"tau_int = {c.tau_int:.4g}, R = " + ", ".join(f"{x:.3f}" for x in c[R_COLUMNS]) +
            f". Models fitted on separate runs ({v['cpu_fit']:.0f} s CPU; their own direct MFPT {f['mfpt']:.4g} "
            f"+- {f['mfpt_se']:.2g}): " + "; ".join(
                f"{r.source[8:]} at tau = {r.tau:g}: {r.mfpt:.4g} +- {r.mfpt_se:.2g}"
                for _, r in tab[tab.source.str.startswith("memory")].iterrows()) +
            ". The plain model's MFPT has no plateau in tau (docs/physics.md, 'The memory of slit passages'), "
            "and the history-augmented one counts the fitting runs' own switches: neither is a kept memory model.")
    return text
