"""Output of the work-precision scene: error against CPU time per regime, the cheapest
method per accuracy and the measured weak orders."""

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from ..stages import output
from ..style import LINESTYLES, MARKERS


def _label(r):
    if r.method in ("ssa", "exact-chain", "exact-diffusion"):
        return r.method
    if r.method == "tau-leap":
        return f"tau-leap {r.tau_error:g}"
    return f"{r.method} dt={r.dt_over_tau:.3g}tau"


@output("work-precision", needs=("work_precision", "weak_order", "work_precision_cheapest"),
        doc="error against CPU time for every method and estimator, the cheapest method per accuracy, weak orders")
def _write_wp(values, out, settings):
    table, exact = values["work_precision"]["table"], values["work_precision"]["exact"]
    wo, orders = values["weak_order"]["table"], values["weak_order"]["orders"]
    best = values["work_precision_cheapest"]
    for df, name in ((table, "work_precision.csv"), (exact, "work_precision_exact_cost.csv"),
                     (best, "work_precision_cheapest.csv"), (wo, "weak_order.csv"), (orders, "weak_order_fit.csv")):
        out.table(df, name)

    fig = Figure(figsize=(13.0, 5.0), layout="constrained")
    axs = fig.subplots(1, 4)
    styles = {}  # one colour, marker and line style per method, the same in every panel
    for ax, (regime, g) in zip(axs, table.groupby("regime", sort=False)):
        g = g.dropna(subset=["se"])
        ref = g.exact_chain.abs().iloc[0]
        g = g.assign(label=[_label(r) for r in g.itertuples()])
        for lab, q in g.groupby("label", sort=False):
            k = styles.setdefault(lab, len(styles))
            q = q.sort_values("cpu_time")
            ax.loglog(q.cpu_time, (q.error_chain.abs() / ref).clip(lower=1e-6), marker=MARKERS[k % len(MARKERS)],
                      ls=LINESTYLES[(k // len(MARKERS)) % len(LINESTYLES)], color=f"C{k % 8}", ms=3, lw=0.8,
                      label=lab)
        # sampling floor: the smallest SE * sqrt(cpu) of any method (SE ~ cpu^-1/2 at fixed setting)
        floor = (g.se / ref * np.sqrt(g.cpu_time)).min()
        c = np.geomspace(g.cpu_time.min() / 3, g.cpu_time.max() * 10, 20)
        ax.loglog(c, floor / np.sqrt(c), color="0.3", ls=(0, (6, 2)), lw=1.2, label="sampling floor (best SE)")
        fp = g[g.method.isin(["em", "weak2"])].exact_own
        if len(fp):
            ax.axhline(abs(fp.iloc[0] - g.exact_chain.iloc[0]) / ref, color="0.3", lw=1.0, ls=":",
                       label="error of the diffusion approximation")
        for r in exact[exact.regime == regime].itertuples():
            ax.axvline(r.cpu_time, color="0.6", lw=0.8, ls="-." if r.method.endswith("chain") else ":")
        ax.set_title(f"{regime}: {g.estimator.iloc[0]}, N = {g.N.iloc[0]}, mu = {g.mu.iloc[0]:g}")
        ax.set_xlabel("CPU time  [s]")
        ax.set_ylabel("|error| / exact value (chain)")
    handles, labels = {}, {}
    for ax in axs[:-1]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=6, fontsize=7,
               title="grey vertical lines: cost of the exact formulas (dash-dot chain, dotted diffusion)")
    ax = axs[-1]
    for meth, g in wo.groupby("method", sort=False):
        ax.errorbar(g.dt_over_tau, g.rel_bias.abs(), yerr=2 * g.rel_se, fmt="o-", ms=3, label=meth)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("dt / tau")
    ax.set_ylabel("|bias| of var(eps) / var_FP")
    ax.set_title("weak order, N = 200, mu = 6")
    ax.legend(loc="upper left")
    out.figure(fig, "work_precision")

    lines = ["Cheapest simulation that reached an accuracy a, i.e. |error| + 2 SE <= a relative to the chain's "
             "exact value, in this run (`work_precision_cheapest.csv`); the exact formula's own cost at the end:", ""]
    for regime, g in best.groupby("regime", sort=False):
        parts = []
        for r in g.itertuples():
            if r.method == "none":
                parts.append(f"a = {r.target:g}: not reached within the budget (best bound {r.bound:.2g})")
            else:
                parts.append(f"a = {r.target:g}: {_label(r)} ({r.cpu_time:.3g} s)")
        lines.append(f"- {regime}: " + "; ".join(parts) + f". Exact chain: {g.exact_chain_cpu.iloc[0]:.2g} s.")
    lines += ["", "Weak order on the stationary variance (slope of log|bias| against log dt):"]
    for r in orders.itertuples():
        lines.append(f"- {r.method}: {r.measured_order:.2f} (nominal {r.nominal_order}; smallest |bias|/SE "
                     f"{r.min_bias_over_se:.1f})")
    return "\n".join(lines)
