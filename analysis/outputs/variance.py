"""Output of the variance scene: the ratio of the exact and simulated within-state std
to the paper's formula, and the window where the formula holds."""

import numpy as np
from matplotlib.figure import Figure

from ..stages import output


@output("variance", needs=("variance_exact", "variance_sim", "variance_window"),
        doc="within-state std of eps against the paper's [4N(mu-4)]^(-1/2): exact chain, Fokker-Planck, "
            "linear noise, Gillespie and Langevin")
def _write_variance(values, out, settings):
    v = settings["variance"]
    table, limit = values["variance_exact"]["table"], values["variance_exact"]["limit"]
    sim = values["variance_sim"]
    win = values["variance_window"]
    for df, name in ((table, "variance_exact.csv"), (limit, "variance_scaling_limit.csv"), (sim, "variance_sim.csv"),
                     (win, "variance_window.csv")):
        out.table(df, name)

    fig = Figure(figsize=(9.5, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.axhspan(1 - v["tolerance"], 1 + v["tolerance"], color="0.9", label=f"within {v['tolerance']:.0%}")
    colors = {}
    for N, g in table.groupby("N"):
        (line,) = ax.plot(g.s, g.R_chain, lw=1.2, label=f"N = {N} exact chain")
        colors[N] = line.get_color()
        ax.plot(g.s, g.R_fp, ls="--", lw=0.8, color=line.get_color())
    big = table[table.N == table.N.max()]
    ax.plot(big.s, big.R_lna, ls=":", color="k", lw=1.0, label=f"linear noise, N = {table.N.max()}")
    ax.plot(limit.s, limit.R_limit, color="k", lw=1.8, alpha=0.6, label="N -> inf, quartic scaling law")
    for meth, mk in (("gillespie", "o"), ("langevin-weak2", "s")):
        g = sim[sim.method == meth]
        ax.errorbar(g.s, g.estimate / g.std_paper, yerr=g.se / g.std_paper, fmt=mk, ms=4, mfc="none",
                    color="k", lw=0.8, label=meth)
    ax.set_xscale("log")
    ax.set_xlabel("sqrt(N) (mu - 4)")
    ax.set_ylabel("std(eps) * sqrt(4 N (mu - 4))")
    ax.set_ylim(0.0, 1.6)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("within-state std over the paper's formula (1 = the formula holds); dashed: Fokker-Planck")
    out.figure(fig, "variance")

    lines = [f"Ratio R = std(eps) / [4N(mu-4)]^(-1/2) of the exact within-state std (chain, halves) over "
             f"{table.N.nunique()} values of N and {table.mu.nunique()} of mu in [{table.mu.min():.4g}, "
             f"{table.mu.max():.4g}]. The paper's formula is within {v['tolerance']:.0%} of the exact std in "
             "(computed on the grid, `variance_window.csv`):", ""]
    for r in win.itertuples():
        head = f"- N = {r.N}: R peaks at {r.R_max:.3f} (sqrt(N)(mu-4) = {r.s_at_R_max:.3g}); "
        if np.isnan(r.mu_lo):
            lines.append(head + "the formula is within the tolerance nowhere past the peak on the grid")
        else:
            lines.append(head + f"within {v['tolerance']:.0%} for {r.mu_lo:.4g} <= mu <= {r.mu_hi:.4g}, i.e. "
                         f"{r.s_lo:.3g} <= sqrt(N)(mu-4) <= {r.s_hi:.3g} ({r.n_points} grid points"
                         + (": R only crosses the band)" if r.n_points == 1 else ")"))
    last = win.iloc[-1]
    if not np.isnan(last.mu_lo):
        lines += ["", f"At the largest N = {int(last.N)} the window is {last.s_lo:.3g} <= sqrt(N)(mu-4) (below: the "
                      f"critical region mu - 4 ~ N^(-1/2), where R overshoots and then falls towards 0) and "
                      f"mu - 4 <= {last.mu_hi - 4:.3g} (above: the nonlinearity of the drift, where the exact "
                      "linear-noise variance departs from its leading order)."]
    inside = np.abs(limit.R_limit.to_numpy() - 1) <= v["tolerance"]
    stays = np.flip(np.logical_and.accumulate(np.flip(inside)))  # within from here on
    if stays.any():
        lines.append(f"In the N -> infinity scaling limit p(x) ~ exp(s x^2 - (8/3) x^4) the ratio stays within "
                     f"{v['tolerance']:.0%} for s >= {limit.s[stays].min():.3g}; below, it first overshoots "
                     f"(max R = {limit.R_limit.max():.3f} at s = {limit.s[limit.R_limit.idxmax()]:.3g}: the two "
                     "states merge and the half-distribution broadens) and then falls to 0 as s -> 0.")
    z = sim.z_own.abs()
    lines += ["", f"Simulations ({len(sim)} estimates, {sim.N.nunique()} N x {sim.mu.nunique()} mu, "
                  f"{v['n_relax']:g} relaxation times x {v['n_replicas']} replicas each): |estimate - exact of "
                  f"their own model| / SE has median {z.median():.2f} and maximum {z.max():.2f} (Gillespie against "
                  "the chain, Langevin against the Fokker-Planck density)."]
    return "\n".join(lines)
