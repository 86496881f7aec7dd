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

import time

import numpy as np
import pandas as pd

from reduced.chain import gillespie, langevin
from reduced.chain.exact.asymptotics import hysteresis_threshold
from reduced.chain.exact.reference import exact_value
from reduced.core.estimators import batch_means, mfpt_estimate
from reduced.theory.models import SimplifiedFlux

from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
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
SECTION = "work-precision"
register_section(SECTION, {
    "budget": Field("float", 20000.0, "simulated time of the largest run, in relaxation times", lo=100.0),
    "n_budgets": Field("int", 3, "run lengths per method, each 4 times the last", lo=1, hi=6),
    "sdeint_budget": Field("float", 100.0, "simulated time of the sdeint runs, in relaxation times", lo=50.0),
    "mfpt_switches": Field("float", 400.0, "switching regime: expected switches of the largest run", lo=30.0),
    "n_replicas": Field("int", 2, "replicas per run", lo=1, hi=1000),
    "weak_order_relax": Field("float", 1e6, "length of the weak-order runs, in relaxation times", lo=1e4),
    "targets": Field("list", [0.1, 0.03, 0.01, 0.003], "relative accuracies for the cheapest-method table",
                     item=positive_float(None)),
    "seed": seed_field(9),
}, "error against CPU time for every method and estimator")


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
    v = settings[SECTION]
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
    v = settings[SECTION]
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


@stage("work_precision_cheapest", reads=(f"{SECTION}.targets",), needs=("work_precision",))
def _cheapest(settings, deps, ctx):
    wp = deps["work_precision"]
    return cheapest(wp["table"], wp["exact"], [float(a) for a in settings[SECTION]["targets"]])
