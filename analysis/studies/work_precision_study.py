"""The ``work-precision`` scene: error against CPU time for every method and estimator.

Three regimes of the simplified model, each with the estimator that matters there:

- ``stationary``: within-state std of eps, N = 200, mu = 6 (the benchmark point of
  ``sanddemon bench stochastic``): moderate N, the diffusion approximation still off by
  a few parts in 1e3;
- ``large-N``: the same estimator at N = 20000, where the exact SSA pays for every event
  and tau-leaping and the Langevin equation should win;
- ``switching``: the mean first-passage time between the states at N = 30, mu = 5,
  where the Langevin equation is biased by the Fokker-Planck barrier.

Methods: Gillespie SSA, tau-leaping (two error parameters), Euler-Maruyama and the weak
order 2 scheme at several dt (in units of the linear relaxation time tau), sdeint's
itoEuler and itoSRI2 (tiny budgets: they are slow), and the exact formulas' own cost.
Each simulated row comes from ``analysis.work_precision.error_vs_time``: the estimate,
its sampling error (batch means; residence times for the MFPT) and its error against
the exact value of the method's own model and of the chain.

The cheapest method for an accuracy a (relative to the chain's exact value, the
physics) is computed from the table: the row of least CPU time whose error bound
|error| + 2 SE is at most a (so a bias hidden by the noise of a short run is not
credited), beside the exact formula's own cost.

The weak order of each integrator is measured on the stationary variance at N = 200,
mu = 6: the bias against the Fokker-Planck value at three dt, long runs so that the bias
is many standard errors, and the slope of log|bias| against log dt (nominal: 1 for
Euler-Maruyama, 2 for the weak2 scheme).
"""

import math
import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from reduced import gillespie, langevin
from reduced.estimators import batch_means, exact_value, mfpt_estimate
from reduced.models import SimplifiedFlux
from reduced.switching import hysteresis_threshold

from ..report import save_figure
from ..scene import SEED, Field, register_section
from ..stages import output, stage
from ..work_precision import error_vs_time
from .common import relaxation_time

REGIMES = {
    "stationary": dict(N=200, mu=6.0, estimator="well_std"),
    "large-N": dict(N=20000, mu=6.0, estimator="well_std"),
    "switching": dict(N=30, mu=5.0, estimator="mfpt"),
}
# Langevin steps per sampling interval (dt_sample = 0.8 tau): dt = 0.2, 0.05, 0.0125 tau
# for Euler-Maruyama, 0.8, 0.2, 0.05 tau for the weak order 2 scheme
STEPS = {"em": (4, 16, 64), "weak2": (1, 4, 16)}
DEFAULTS = dict(budget=20000.0, n_budgets=3, sdeint_budget=100.0, mfpt_switches=400.0, n_replicas=2,
                weak_order_relax=1e6, targets=[0.1, 0.03, 0.01, 0.003], seed=9)
register_section("work-precision", {
    "budget": Field("float", lo=100.0), "n_budgets": Field("int", lo=1, hi=6), "sdeint_budget": Field("float", lo=50.0),
    "mfpt_switches": Field("float", lo=30.0), "n_replicas": Field("int", lo=1),
    "weak_order_relax": Field("float", lo=1e4), "targets": Field("list"), "seed": SEED})
SECTION = "work-precision"


def wp_settings(settings):
    return DEFAULTS | settings.get(SECTION, {})


def _section(settings):
    return wp_settings({SECTION: {k.split(".", 1)[1]: v for k, v in settings.items()}})


def _runs(regime, tau, T_switch, v):
    """(method, dt, t_end) list and dt_sample for one regime."""
    dts = 0.8 * tau  # sampling interval; every dt divides it
    scale = [4 ** k for k in range(v["n_budgets"])]
    if regime == "switching":
        t0 = v["mfpt_switches"] * T_switch / 4 ** (v["n_budgets"] - 1) / v["n_replicas"]
    else:
        t0 = v["budget"] * tau / 4 ** (v["n_budgets"] - 1) / v["n_replicas"]
    runs = [("ssa", None, t0 * s) for s in scale]
    runs += [("tau-leap", None, t0 * s) for s in scale]  # tau_error set per call
    for meth, ks in STEPS.items():
        for k in ks:
            if regime == "large-N" and k == 64:
                continue
            runs += [(meth, dts / k, t0 * s) for s in scale]
    return runs, dts


def _exact_cost(model, estimator, eps_in):
    rows = []
    for of in ("chain", "diffusion"):
        c0 = time.process_time()
        val = exact_value(model, estimator, of=of, eps_in=eps_in)
        rows.append(dict(method=f"exact-{of}", cpu_time=max(time.process_time() - c0, 1e-6), estimate=val))
    return rows


@stage("work_precision", reads=(f"{SECTION}.budget", f"{SECTION}.n_budgets", f"{SECTION}.sdeint_budget",
                                f"{SECTION}.mfpt_switches", f"{SECTION}.n_replicas", f"{SECTION}.seed"))
def _work_precision(settings, deps, ctx):
    v = _section(settings)
    tables, exact_rows = [], []
    for j, (name, reg) in enumerate(REGIMES.items()):
        m = SimplifiedFlux(reg["N"], reg["mu"])
        tau, _ = relaxation_time(m)
        est = reg["estimator"]
        eps_in = hysteresis_threshold(m) if est == "mfpt" else None
        T_switch = exact_value(m, "mfpt", of="chain", eps_in=eps_in) if est == "mfpt" else None
        runs, dts = _runs(name, tau, T_switch, v)
        kw = dict(dt_sample=dts, n_replicas=v["n_replicas"], discard=20, n_batches=20)
        parts = []
        ssa_like = [r for r in runs if r[0] != "tau-leap"]
        parts.append(error_vs_time(m, est, ssa_like, seed=[v["seed"], j, 0], **kw).assign(tau_error=np.nan))
        leap = [r for r in runs if r[0] == "tau-leap"]
        for i, te in enumerate((0.1, 0.03)):
            parts.append(_tau_leap_rows(m, est, leap, te, [v["seed"], j, 1 + i], kw))
        # sdeint: the reference path, slow; one small budget each
        # (not for the MFPT: a few switches would take sdeint minutes)
        t_sd = v["sdeint_budget"] * tau
        sd = [("sdeint-euler", dts / 16, t_sd), ("sdeint-sri2", dts / 4, t_sd)]
        if est != "mfpt":
            try:
                parts.append(error_vs_time(m, est, sd, seed=[v["seed"], j, 9], **kw).assign(tau_error=np.nan))
            except FloatingPointError as err:  # sdeint does not reflect at the walls
                parts.append(pd.DataFrame([dict(method="sdeint", estimator=est, note=str(err))]))
        t = pd.concat(parts, ignore_index=True)
        t["regime"], t["N"], t["mu"], t["tau"] = name, reg["N"], reg["mu"], tau
        t["dt_over_tau"] = t.dt / tau
        tables.append(t)
        exact_rows += [dict(r, regime=name, estimator=est) for r in _exact_cost(m, est, eps_in)]
    return {"table": pd.concat(tables, ignore_index=True), "exact": pd.DataFrame(exact_rows)}


def _tau_leap_rows(model, est, runs, tau_error, seed, kw):
    """Rows of ``error_vs_time``'s layout for tau-leaping at one error parameter (which
    ``error_vs_time`` does not pass on)."""
    eps_in = hysteresis_threshold(model) if est == "mfpt" else None
    exact_chain = exact_value(model, est, of="chain", eps_in=eps_in)
    rows = []
    for (method, dt, t_end), ss in zip(runs, np.random.SeedSequence(seed).spawn(len(runs))):
        r = gillespie.simulate(model, t_end, kw["dt_sample"], n_replicas=kw["n_replicas"], rng=ss,
                               method="tau-leap", tau_error=tau_error, eps_in=eps_in)
        if est == "mfpt":
            fp = mfpt_estimate(r.switching)
            e, se = fp.mfpt, fp.stderr
        else:
            e, se = batch_means(r.eps, est, n_batches=kw["n_batches"], discard=kw["discard"])
        rows.append(dict(estimator=est, method="tau-leap", dt=np.nan, t_end=t_end, n_replicas=kw["n_replicas"],
                         cpu_time=r.cpu_time, estimate=e, se=se, exact_own=exact_chain, error_own=e - exact_chain,
                         exact_chain=exact_chain, error_chain=e - exact_chain,
                         z=(e - exact_chain) / se if se > 0 else np.nan, seed=str(seed), tau_error=tau_error))
    return pd.DataFrame(rows)


@stage("weak_order", reads=(f"{SECTION}.weak_order_relax", f"{SECTION}.n_replicas", f"{SECTION}.seed"))
def _weak_order(settings, deps, ctx):
    v = _section(settings)
    m = SimplifiedFlux(200, 6.0)
    tau, _ = relaxation_time(m)
    var_fp = exact_value(m, "well_std", of="diffusion") ** 2
    rows = []
    plan = {"em": (0.4, 0.2, 0.1), "weak2": (0.8, 0.56, 0.4)}  # dt / tau: bias >> sampling error
    for i, (meth, fracs) in enumerate(plan.items()):
        for k, f in enumerate(fracs):
            dt = f * tau
            r = langevin.simulate(m, v["weak_order_relax"] * tau, dt, 4 * dt, method=meth, n_replicas=v["n_replicas"],
                                  rng=np.random.SeedSequence([v["seed"], 100 + i, k]), eps_in=None)
            s, se = batch_means(r.eps, "well_std", n_batches=20, discard=20)
            rows.append(dict(method=meth, dt_over_tau=f, var=s * s, se=2 * s * se, var_fp=var_fp,
                             rel_bias=s * s / var_fp - 1, rel_se=2 * s * se / var_fp, cpu_time=r.cpu_time))
    t = pd.DataFrame(rows)
    orders = []
    for meth, g in t.groupby("method", sort=False):
        w = 1.0 / (g.rel_se / g.rel_bias.abs()) ** 2
        p = np.polyfit(np.log(g.dt_over_tau), np.log(g.rel_bias.abs()), 1, w=np.sqrt(w))[0]
        orders.append(dict(method=meth, measured_order=p, nominal_order={"em": 1, "weak2": 2}[meth],
                           min_bias_over_se=float((g.rel_bias.abs() / g.rel_se).min())))
    return {"table": t, "orders": pd.DataFrame(orders)}


def cheapest(table, exact, targets):
    """Per regime and target accuracy a (relative to the chain's exact value), the
    cheapest row of the table that demonstrably reached it, |error| + 2 SE <= a, with
    its CPU time, beside the exact formula's cost. A bias hidden by the sampling error
    of a short run is not credited: the SE enters the bound."""
    rows = []
    for regime, g in table.groupby("regime", sort=False):
        g = g.dropna(subset=["se"])
        ref = g.exact_chain.abs()
        bound = (g.error_chain.abs() + 2 * g.se) / ref
        ex = exact[(exact.regime == regime) & (exact.method == "exact-chain")].cpu_time.iloc[0]
        for a in targets:
            ok = g[bound <= a]
            if len(ok):
                r = ok.loc[ok.cpu_time.idxmin()]
                rows.append(dict(regime=regime, target=a, method=r.method, dt_over_tau=r.dt_over_tau,
                                 tau_error=r.tau_error, cpu_time=float(r.cpu_time),
                                 bound=float(bound[r.name]), exact_chain_cpu=float(ex)))
            else:
                rows.append(dict(regime=regime, target=a, method="none", dt_over_tau=np.nan, tau_error=np.nan,
                                 cpu_time=np.inf, bound=float(bound.min()), exact_chain_cpu=float(ex)))
    return pd.DataFrame(rows)


def _label(r):
    if r.method in ("ssa", "exact-chain", "exact-diffusion"):
        return r.method
    if r.method == "tau-leap":
        return f"tau-leap {r.tau_error:g}"
    return f"{r.method} dt={r.dt_over_tau:.3g}tau"


@output("work-precision", needs=("work_precision", "weak_order"),
        doc="error against CPU time for every method and estimator, the cheapest method per accuracy, weak orders")
def _write_wp(values, out, settings):
    v = wp_settings(settings)
    table, exact = values["work_precision"]["table"], values["work_precision"]["exact"]
    wo, orders = values["weak_order"]["table"], values["weak_order"]["orders"]
    targets = [float(a) for a in v["targets"]]
    best = cheapest(table, exact, targets)
    table.to_csv(out / "work_precision.csv", index=False)
    exact.to_csv(out / "work_precision_exact_cost.csv", index=False)
    best.to_csv(out / "work_precision_cheapest.csv", index=False)
    wo.to_csv(out / "weak_order.csv", index=False)
    orders.to_csv(out / "weak_order_fit.csv", index=False)

    fig = Figure(figsize=(13.0, 4.2), layout="constrained")
    axs = fig.subplots(1, 4)
    for ax, (regime, g) in zip(axs, table.groupby("regime", sort=False)):
        g = g.dropna(subset=["se"])
        ref = g.exact_chain.abs().iloc[0]
        g = g.assign(label=[_label(r) for r in g.itertuples()])
        for lab, q in g.groupby("label", sort=False):
            q = q.sort_values("cpu_time")
            ax.loglog(q.cpu_time, (q.error_chain.abs() / ref).clip(lower=1e-6), "o-", ms=3, lw=0.8, label=lab)
        # sampling floor: the smallest SE * sqrt(cpu) of any method (SE ~ cpu^-1/2 at fixed setting)
        k = (g.se / ref * np.sqrt(g.cpu_time)).min()
        c = np.geomspace(g.cpu_time.min() / 3, g.cpu_time.max() * 10, 20)
        ax.loglog(c, k / np.sqrt(c), "k--", lw=1.0, label="sampling floor (best SE)")
        fp = g[g.method.isin(["em", "weak2"])].exact_own
        if len(fp):
            ax.axhline(abs(fp.iloc[0] - g.exact_chain.iloc[0]) / ref, color="r", lw=0.8, ls=":",
                       label="diffusion approx. error")
        for r in exact[exact.regime == regime].itertuples():
            ax.axvline(r.cpu_time, color="0.5", lw=0.8, ls="-." if r.method.endswith("chain") else ":")
        ax.set_title(f"{regime}: {g.estimator.iloc[0]}, N = {g.N.iloc[0]}, mu = {g.mu.iloc[0]:g}", fontsize=8)
        ax.set_xlabel("CPU time (s)")
        ax.set_ylabel("|error| / exact (chain)")
        ax.legend(fontsize=5, ncol=2)
    ax = axs[-1]
    for meth, g in wo.groupby("method", sort=False):
        ax.errorbar(g.dt_over_tau, g.rel_bias.abs(), yerr=2 * g.rel_se, fmt="o-", ms=3, label=meth)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("dt / tau")
    ax.set_ylabel("|bias| of var(eps) / var_FP")
    ax.set_title("weak order, N = 200, mu = 6", fontsize=8)
    ax.legend(fontsize=7)
    files = ["work_precision.csv", "work_precision_exact_cost.csv", "work_precision_cheapest.csv", "weak_order.csv",
             "weak_order_fit.csv"] + [p.name for p in save_figure(fig, out, "work_precision")]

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
    return files, "\n".join(lines)
