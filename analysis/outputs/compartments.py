"""Outputs of the K-compartment scenes: the bifurcation diagram for K = 2..5 with its
saddle-nodes, the exact stationary law of the cluster fraction, and the life time of a
cluster past its saddle-node."""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..stages import output
from ..style import time_label


def _bifurcation_figure(states, saddles, Ks):
    """One panel per K: the occupations x_hi and x_lo of every state against mu, stable
    solid, unstable dashed; multi-peaked states in grey. Along a branch x_hi is monotone,
    so each branch is drawn as a curve ordered by x_hi."""
    fig = Figure(figsize=(max(4.0, 2.9 * len(Ks)), 3.4), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(Ks), sharey=True))
    for ax, K in zip(axs, Ks):
        s = states[states.K == K]
        for (peaks, stable), g in s.groupby(["peaks", "stable"]):
            g = g.drop_duplicates(["mu", "x_hi"])
            style = dict(color="k" if peaks <= 1 else "0.6", ls="-" if stable else "--", lw=1.4 if stable else 0.8)
            kind = "uniform" if peaks == 0 else "one-peaked" if peaks == 1 else None
            label = f"{kind}, {'stable' if stable else 'unstable'}" if kind else None
            if peaks == 0:
                g = g.sort_values("mu")
                ax.plot(g.mu, g.x_hi, label=label, **style)
                continue
            # a branch's stable (or unstable) part may come in pieces: break where mu jumps
            # both halves of a branch end at its saddle-nodes
            fold = saddles[(saddles.K == K) & (saddles.peaks == peaks)][["mu", "x_hi", "x_lo"]]
            g = pd.concat([g[["mu", "x_hi", "x_lo"]], fold]).sort_values("x_hi")
            jump = np.abs(np.diff(g.mu.to_numpy())) > 5.0 * np.diff(np.unique(s.mu)).max()
            cut = np.concatenate([[0], np.nonzero(jump)[0] + 1, [len(g)]])
            for i, (a, b) in enumerate(zip(cut[:-1], cut[1:])):
                piece = g.iloc[a:b]
                ax.plot(piece.mu, piece.x_hi, label=label if i == 0 else None, **style)
                ax.plot(piece.mu, piece.x_lo, **style)
        sn = saddles[saddles.K == K]
        ax.plot(sn.mu, sn.x_hi, "o", mfc="none", color="#D55E00", ms=6, label="saddle-node")
        ax.axvline(K * K, color="#0072B2", lw=0.8, ls=":", label="mu = K^2")
        ax.set_title(f"K = {K}")
        ax.set_xlabel("mu (reduced units)")
    axs[0].set_ylabel("occupations N_k / N of each state")
    axs[-1].legend(fontsize=6, loc="center right")
    return fig


@output("compartments", needs=("compartments_bifurcation", "compartments_law", "compartments_discs",
                               "compartments_ramp_discs", "compartments_ramp_chain"),
        doc="K compartments: the mean-field bifurcation diagram for each K with its saddle-nodes (PRE 63, 061304 "
            "style), the exact stationary law of the cluster fraction max_k N_k / N, discs at a few heights against "
            "the exact chain with the paper's rates, and a ramp of h up and down (hysteresis)")
def _write_compartments(values, out, settings):
    bif, law = values["compartments_bifurcation"], values["compartments_law"]
    v = settings["compartments"]
    out.table(bif["states"], "compartments_states.csv")
    out.table(bif["saddle_nodes"], "compartments_saddle_nodes.csv")
    out.table(bif["summary"], "compartments_summary.csv")
    out.table(law, "compartments_law.csv")
    out.figure(_bifurcation_figure(bif["states"], bif["saddle_nodes"], v["K"]), "compartments_bifurcation")

    fig = Figure(figsize=(6.4, 3.8), layout="constrained")
    ax = fig.subplots()
    for mu, g in law.groupby("mu"):
        ax.semilogy(g.fraction, g.probability, lw=1.2, label=f"mu = {mu:g}")
    ax.set_ylim(max(1e-12, law.probability[law.probability > 0].min()), 1.0)
    ax.set_xlabel("cluster fraction max_k N_k / N")
    ax.set_ylabel("exact stationary probability")
    ax.set_title(f"hopping chain, K = {v['law_K']} in a row, N = {v['law_N']}")
    ax.legend(fontsize=7)
    out.figure(fig, "compartments_law")

    discs_text = _write_discs(values["compartments_discs"], values["compartments_ramp_discs"],
                              values["compartments_ramp_chain"], out, v)

    lines = []
    for r in bif["summary"].itertuples():
        if r.K == 2:
            lines.append(f"- K = 2: the pitchfork at mu = 4 (uniform state unstable beyond {r.uniform_instability:g}).")
        else:
            lines.append(f"- K = {r.K}: one-peaked states from the saddle-node mu_sn = {r.saddle_node_mu:.4f}; the "
                         f"uniform state loses stability at mu = {r.uniform_instability:g} = K^2: both stable "
                         f"(hysteresis) for {r.saddle_node_mu:.3f} < mu < {r.K_squared}.")
    peaks = []
    for mu, g in law.groupby("mu"):
        p = g.probability.to_numpy()
        top = g.fraction.to_numpy()[np.argmax(p)]
        peaks.append(f"mu = {mu:g}: most probable cluster fraction {top:.3f}")
    return ("Mean-field bifurcation diagram of K compartments in a row, simplified flux in reduced units "
            "(`reduced.compartments.bifurcation_mu`; every saddle-node by a root solve):\n" + "\n".join(lines) +
            f"\n\nExact stationary law of the cluster fraction of the hopping chain (K = {v['law_K']}, "
            f"N = {v['law_N']}, product form): " + "; ".join(peaks) + ".\n\n" + discs_text)


def _ramp_gap(m):
    """Largest |down - up| of the mean cluster fraction at one height, and that height."""
    up = m[m.direction == "up"].set_index("h").cluster_fraction
    down = m[m.direction == "down"].set_index("h").cluster_fraction
    both = up.index.intersection(down.index)
    gap = (down[both] - up[both]).abs()
    return float(gap.max()), float(gap.idxmax())


def _write_discs(discs, ramp, ramp_chain, out, v):
    t, hists = discs["table"], discs["histograms"]
    out.table(t, "compartments_discs.csv")
    out.table(hists, "compartments_discs_histograms.csv")
    out.table(ramp, "compartments_ramp_discs.csv")
    out.table(ramp_chain, "compartments_ramp_chain.csv")
    fig = Figure(figsize=(10.0, 3.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    a.errorbar(t.h, t.disc_mean, yerr=2 * t.disc_se, fmt="o", color="k", ms=4, capsize=2, label="discs (2 SE)")
    a.plot(t.h, t.chain_mean, "s--", color="#0072B2", ms=4, mfc="none", label="exact chain, paper's rates")
    a.set_xlabel("slit height h")
    a.set_ylabel("mean cluster fraction max_k N_k / N")
    a.set_title(f"K = {v['disc_K']}, N = {v['disc_N']}, even start")
    a.legend(fontsize=7)
    m = ramp.groupby(["direction", "step", "h"], as_index=False).cluster_fraction.mean()
    mc = ramp_chain.groupby(["direction", "step", "h"], as_index=False).cluster_fraction.mean()
    for direction, color, mk in (("up", "#D55E00", ">"), ("down", "#009E73", "<")):
        g = m[m.direction == direction].sort_values("step")
        b.plot(g.h, g.cluster_fraction, marker=mk, color=color, label=f"discs, h {direction}")
        g = mc[mc.direction == direction].sort_values("step")
        b.plot(g.h, g.cluster_fraction, marker=mk, color=color, ls="--", mfc="none",
               label=f"chain (paper's rates), h {direction}")
    b.set_xlabel("slit height h")
    b.set_ylabel("cluster fraction (second half of each step)")
    b.set_title(f"ramp of h up and down ({v['ramp_t_step']:g} time units per step)")
    b.legend(fontsize=7)
    out.figure(fig, "compartments_discs")
    rows = "; ".join(f"h = {r.h:g}: discs {r.disc_mean:.3f} +- {r.disc_se:.3f}, chain {r.chain_mean:.3f} "
                     f"(mean-field stable: {r.stable_states})" for r in t.itertuples())
    gap, where = _ramp_gap(m)
    gap_c, where_c = _ramp_gap(mc)
    return (f"Discs, K = {v['disc_K']} in a row, N = {v['disc_N']}, even start (mean cluster fraction, batch means "
            f"over the pooled replicas; the exact chain with the paper's hydrodynamic rates): {rows}.\n\n"
            f"Ramp of h up and down ({v['ramp_t_step']:g} time units per height, {ramp.replica.nunique()} replicas): "
            f"largest difference between the two directions at one height {gap:.3f} (at h = {where:g}); "
            f"the chain with the paper's rates on the same schedule ({ramp_chain.replica.nunique()} replicas): "
            f"{gap_c:.3f} (at h = {where_c:g}).")


@output("collapse", needs=("collapse_meanfield", "collapse_chain", "collapse_discs"),
        doc="life time of a cluster past its saddle-node against the distance: mean field, bottleneck law, "
            "exact chain for several N, discs against the mean field with the paper's rates")
def _write_collapse(values, out, settings):
    mf, ch = values["collapse_meanfield"], values["collapse_chain"]
    t, c = mf["table"], ch["table"]
    K = settings["collapse"]["K"]
    out.table(t, "collapse_meanfield.csv")
    out.table(c, "collapse_chain.csv")
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.loglog(t.distance, t.bottleneck, color="k", lw=0.8, ls="--",
              label=f"bottleneck law {mf['prefactor']:.1f} (mu_sn - mu)^(-1/2)")
    ax.loglog(t.distance, t.lifetime, "o-", color="k", ms=4, label="mean field")
    for N, g in c[c.distance > 0].groupby("N"):
        ax.loglog(g.distance, g.lifetime, "s-", ms=3, lw=1.0, mfc="none", label=f"exact chain, N = {N}")
    ax.set_xlabel("(mu_sn - mu) / mu_sn")
    ax.set_ylabel("life time of the cluster, " + time_label("tau"))
    ax.set_title(f"K = {K} in a row, cluster started in compartment 0")
    ax.legend(fontsize=7)
    out.figure(fig, "collapse")
    fold = c[c.distance == 0.0]
    closest = t.nsmallest(1, "distance").iloc[0]
    return (f"K = {K}: saddle-node at mu_sn = {mf['mu_sn']:.6f} (cluster fraction {mf['x_sn'][0]:.4f}); the cluster "
            f"counts as collapsed when x_0 < {mf['threshold']:.4f}. Normal form dy/dtau = a (mu - mu_sn) + b y^2 with "
            f"a = {mf['a']:.4g}, b = {mf['b']:.4g}: life time pi / sqrt(a b (mu_sn - mu)) = {mf['prefactor']:.3f} "
            f"(mu_sn - mu)^(-1/2) (`reduced.compartments.collapse`).\n\n"
            f"Mean field: at (mu_sn - mu)/mu_sn = {closest.distance:g} the life time is {closest.lifetime:.4g}, "
            f"{closest.ratio:.4f} of the bottleneck law; measured exponent over the three smallest distances "
            f"{mf['exponent']:.3f} (law: -1/2).\n\n"
            "Exact chain (mean first-passage time on the composition lattice from (N, 0, ...)): noise ends the "
            "lingering early, so the life time saturates near the fold; at the fold itself " +
            ", ".join(f"N = {int(r.N)}: {r.lifetime:.4g}" for r in fold.itertuples()) +
            f"; T = A N^p + C through the three largest N gives p = {ch['fold_growth_exponent']:.3f} (noisy saddle-node: "
            "1/3). Times are "
            "tau = N F0 t.\n\n" + _write_collapse_discs(values["collapse_discs"], out, settings))


def _write_collapse_discs(discs, out, settings):
    t = discs["table"]
    v = settings["collapse"]
    out.table(t, "collapse_discs.csv")
    fig = Figure(figsize=(6.0, 4.0), layout="constrained")
    ax = fig.subplots()
    ax.errorbar(t.h, t.disc_lifetime, yerr=2 * t.disc_lifetime_se, fmt="o", color="k", ms=4, capsize=2,
                label="discs (2 SE over the replicas that collapsed)")
    ax.plot(t.h, t.meanfield_paper_rates, "s--", color="#0072B2", mfc="none", ms=4,
            label="mean field, paper's rates")
    ax.axhline(discs["t_max"], color="0.6", lw=0.8, ls=":", label="run length (censoring)")
    ax.set_yscale("log")
    ax.set_xlabel("slit height h")
    ax.set_ylabel("life time of the cluster, " + time_label("sim"))
    ax.set_title(f"K = {v['K']}, N = {v['disc_N']}, every disc in compartment 0 at t = 0")
    ax.legend(fontsize=7)
    out.figure(fig, "collapse_discs")
    rows = "; ".join(f"h = {r.h:g}: discs {r.disc_lifetime:.4g} +- {r.disc_lifetime_se:.2g} ({r.collapsed} "
                     f"collapsed, {r.censored} censored at {discs['t_max']:g}), mean field {r.meanfield_paper_rates:.4g}"
                     for r in t.itertuples())
    return (f"Discs (K = {v['K']}, N = {v['disc_N']}, the cluster collapsed when compartment 0 holds at most "
            f"{discs['threshold']:.4f} N; times in the simulation's units): {rows}.")
