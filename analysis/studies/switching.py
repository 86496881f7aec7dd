"""The ``switching`` scene: mean first-passage times between the two states.

For the simplified model at several mu and N: the exact chain MFPT between the
hysteresis thresholds +-eps_in (``reduced.exact.log_mfpt``), the Fokker-Planck MFPT of the
Langevin equation (``log_fp_mfpt``), Kramers' formula (``log_kramers_mfpt``, well to the
other well) and the master-equation WKB estimate. Simulations (Gillespie SSA for the
chain, the weak order 2 Langevin scheme for the diffusion) where enough switches fit into
the scene's budget, with standard errors; the residence-time distribution against an
exponential; the factor T_chain / T_FP by which the Langevin equation misses the exact
switching time, and its growth exp(N (dS - dS_FP)) (NOTES.md, "WKB vs Fokker-Planck").

WKB estimate (derived here; Laplace evaluation of the exact birth-death sum). The exact
MFPT from the well n_m past the saddle n_s is ``sum_k (sum_{l<=k} pi(l)) / (pi(k) W+(k))``;
Gaussian sums around the well and the saddle give
``T ~ 2 pi N pi(n_m) / (pi(n_s) W(n_s) sqrt(|u'_m u'_s|))``, u = ln(W+/W-) as a function of
eps. Detailed balance summed at midpoints gives ``ln pi(n_m)/pi(n_s) = N dS - ln(W_m/W_s)``
(W = W+ = W- at a fixed point), hence

    T_WKB = 2 pi N exp(N dS) / (W_m sqrt(|u'_m u'_s|)).

Kramers' formula for the diffusion (a' = W u'/N, b^2 = 2W/N^2 at fixed points) is the
same expression with dS_FP in place of dS, so ``T_WKB = T_Kramers exp(N (dS - dS_FP))``.
"""

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy import stats

from reduced import exact, gillespie, langevin
from reduced.estimators import mfpt_estimate
from reduced.models import SimplifiedFlux
from reduced.switching import hysteresis_threshold, residence_times, survival_function

from ..report import save_figure
from ..scene import POS, SEED, Field, register_section
from ..stages import output, stage
from .common import list_of, relaxation_time

DEFAULTS = dict(N=[10, 20, 30, 40, 60, 80, 120, 160, 240, 320], mu=[4.5, 5.0, 6.0], fraction=0.5,
                target_switches=400, min_switches=50, max_events=4e8, max_steps=4e8, n_replicas=1,
                dt_relax=0.025, seed=7)
register_section("switching", {
    "N": Field("list"), "mu": Field("list"), "fraction": Field("float", **POS, hi=0.95),
    "target_switches": Field("int", lo=2), "min_switches": Field("int", lo=2),
    "max_events": Field("float", **POS), "max_steps": Field("float", **POS), "n_replicas": Field("int", lo=1),
    "dt_relax": Field("float", **POS, hi=0.5), "seed": SEED})


def switching_settings(settings):
    v = DEFAULTS | settings.get("switching", {})
    v["N"] = list_of("switching", "N", v["N"], int, lo=4)
    v["mu"] = list_of("switching", "mu", v["mu"], float, lo=4.0, lo_open=True)
    return v


def _section(settings):
    return switching_settings({"switching": {k.split(".")[1]: val for k, val in settings.items()}})


def thresholds(N, eps_in):
    """Particle numbers of the hysteresis thresholds (as in ``reduced.estimators``)."""
    n_hi = int(math.ceil(N * (0.5 + eps_in) - 1e-9))
    return N - n_hi, n_hi


def exact_row(N, mu, fraction):
    """All reference switching times at one point, as logs (they overflow quickly)."""
    m = SimplifiedFlux(N, mu)
    eps_in = hysteresis_threshold(m, fraction)
    lo, hi = thresholds(N, eps_in)
    dS, dS_fp = exact.wkb_barrier(m), exact.fp_barrier(m)
    log_k = exact.log_kramers_mfpt(m, "other_well")
    row = dict(N=N, mu=mu, eps_in=eps_in, dS=dS, dS_fp=dS_fp,
               log_T_chain=exact.log_mfpt(m, hi, lo), log_T_fp=exact.log_fp_mfpt(m, eps_in, -eps_in),
               log_T_kramers=log_k, log_T_wkb=log_k + N * (dS - dS_fp))
    row["log_miss"] = row["log_T_chain"] - row["log_T_fp"]
    return row


@stage("switching_exact", reads=("switching.N", "switching.mu", "switching.fraction"))
def _switching_exact(settings, deps, ctx):
    v = _section(settings)
    return pd.DataFrame([exact_row(N, mu, v["fraction"]) for mu in v["mu"] for N in v["N"]])


def _budget(model, T, tau, v):
    """Observation time per replica for ~target_switches switches in all, and whether the
    SSA and the Langevin run fit the budgets (events, steps) with >= min_switches."""
    # events per unit time ~ the total rate at the stable state
    N = model.N
    e = relaxation_time(model)[1]
    rate = float(np.exp(np.logaddexp(model.log_rate(np.array([N * (0.5 + e)])),
                                     model.log_rate(np.array([N * (0.5 - e)])))[0]))
    t_total = v["target_switches"] * T
    t_min = v["min_switches"] * T
    dt = v["dt_relax"] * tau
    ssa_time = min(t_total, v["max_events"] / rate)
    lan_time = min(t_total, v["max_steps"] * dt)
    return (ssa_time if ssa_time >= t_min else None), (lan_time if lan_time >= t_min else None), dt


@stage("switching_sim", needs=("switching_exact",),
       reads=("switching.target_switches", "switching.min_switches", "switching.max_events",
              "switching.max_steps", "switching.n_replicas", "switching.dt_relax", "switching.seed"))
def _switching_sim(settings, deps, ctx):
    v = _section(settings)
    R = v["n_replicas"]
    rows, residences = [], {}
    for k, ex in enumerate(deps["switching_exact"].itertuples()):
        m = SimplifiedFlux(ex.N, ex.mu)
        tau, _ = relaxation_time(m)
        T_chain, T_fp = math.exp(ex.log_T_chain), math.exp(ex.log_T_fp)
        t_ssa, _, dt = _budget(m, T_chain, tau, v)
        _, t_lan, _ = _budget(m, T_fp, tau, v)
        ss = np.random.SeedSequence([v["seed"], k]).spawn(2)
        for method, t_all, exact_own in (("gillespie", t_ssa, T_chain), ("langevin-weak2", t_lan, T_fp)):
            if t_all is None:
                continue
            t_end = t_all / R
            if method == "gillespie":
                r = gillespie.simulate(m, t_end, t_end / 4, n_replicas=R, rng=ss[0], eps_in=ex.eps_in)
            else:
                n = max(4, int(math.ceil(t_end / dt / 4)))
                r = langevin.simulate(m, 4 * n * dt, dt, n * dt, method="weak2", n_replicas=R, rng=ss[1],
                                      eps_in=ex.eps_in)
            times = np.concatenate([residence_times(r.switching, state=s) for s in (1, -1)])
            if times.size < v["min_switches"]:  # too few for an honest standard error
                continue
            fp = mfpt_estimate(r.switching)
            est, se, count = fp.mfpt, fp.stderr, fp.count
            ks = stats.kstest(times, "expon", args=(0.0, exact_own))
            rows.append(dict(N=ex.N, mu=ex.mu, method=method, estimate=est, se=se, count=count,
                             exact_own=exact_own, z=(est - exact_own) / se, ks_stat=ks.statistic,
                             ks_pvalue=ks.pvalue, t_observed=t_end * R, cpu_time=r.cpu_time))
            residences[(ex.N, ex.mu, method)] = times
    return {"table": pd.DataFrame(rows), "residences": residences}


def miss_growth(table):
    """Per mu, least-squares slope of ln(T_chain / T_FP) against N, beside the predicted
    dS - dS_FP (the barrier difference per particle)."""
    rows = []
    for mu, g in table.groupby("mu"):
        big = g[g.N >= g.N.median()]  # the asymptotic regime: the larger half of the N
        slope = np.polyfit(big.N, big.log_miss, 1)[0] if len(big) >= 2 else np.nan
        rows.append(dict(mu=mu, slope=slope, dS_minus_dS_fp=float(g.dS.iloc[0] - g.dS_fp.iloc[0]),
                         miss_at_largest_N=float(math.exp(g.log_miss.iloc[-1])), largest_N=int(g.N.iloc[-1])))
    return pd.DataFrame(rows)


@output("switching", needs=("switching_exact", "switching_sim"),
        doc="mean first-passage times between the states: exact chain, Fokker-Planck, Kramers, WKB, simulations")
def _write_switching(values, out, settings):
    ex = values["switching_exact"]
    sim, res = values["switching_sim"]["table"], values["switching_sim"]["residences"]
    growth = miss_growth(ex)
    ex.to_csv(out / "switching_exact.csv", index=False)
    sim.to_csv(out / "switching_sim.csv", index=False)
    growth.to_csv(out / "switching_miss_growth.csv", index=False)

    fig = Figure(figsize=(11.0, 3.8), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for mu, g in ex.groupby("mu"):
        (line,) = a.semilogy(g.N, np.exp(g.log_T_chain), lw=1.4, label=f"mu = {mu:g} chain")
        col = line.get_color()
        a.semilogy(g.N, np.exp(g.log_T_fp), "--", color=col, lw=1.0)
        a.semilogy(g.N, np.exp(g.log_T_kramers), ":", color=col, lw=1.0)
        a.semilogy(g.N, np.exp(g.log_T_wkb), "-.", color=col, lw=1.0)
        s = sim[sim.mu == mu]
        for meth, mk in (("gillespie", "o"), ("langevin-weak2", "s")):
            q = s[s.method == meth]
            a.errorbar(q.N, q.estimate, yerr=q.se, fmt=mk, mfc="none", color=col, ms=4, lw=0.8)
        b.semilogy(g.N, np.exp(g.log_miss), "o-", color=col, ms=3, label=f"mu = {mu:g}")
    a.set_xlabel("N")
    a.set_ylabel("MFPT (1/F0)")
    a.set_title("solid chain, -- Fokker-Planck, : Kramers, -. WKB;\no SSA, s Langevin", fontsize=8)
    a.legend(fontsize=7)
    b.set_xlabel("N")
    b.set_ylabel("T_chain / T_FP")
    b.set_title("how much the Langevin equation misses", fontsize=8)
    b.legend(fontsize=7)
    if res:
        key = max((k for k in res if k[2] == "gillespie"), key=lambda k: res[k].size, default=next(iter(res)))
        times = res[key]
        t, S = survival_function(times)
        row = sim[(sim.N == key[0]) & (sim.mu == key[1]) & (sim.method == key[2])].iloc[0]
        c.semilogy(t, S, ".", ms=2, label=f"{key[2]}, N = {key[0]}, mu = {key[1]:g} ({times.size} residences)")
        tt = np.linspace(0, t.max(), 100)
        c.semilogy(tt, np.exp(-tt / row.exact_own), "k-", lw=1, label="exp(-t / exact MFPT)")
        c.set_ylim(max(0.5 / times.size, 1e-4), 1.1)
        c.set_xlabel("residence time")
        c.set_ylabel("P(T > t)")
        c.legend(fontsize=7)
        pd.DataFrame({"t": t, "survival": S, "exponential": np.exp(-t / row.exact_own)}).to_csv(
            out / "switching_survival.csv", index=False)
    files = ["switching_exact.csv", "switching_sim.csv", "switching_miss_growth.csv"]
    files += (["switching_survival.csv"] if res else []) + [p.name for p in save_figure(fig, out, "switching")]

    lines = [f"Mean first-passage time between the hysteresis thresholds +-eps_in (half way to the stable "
             f"states) for N in {sorted(map(int, ex.N.unique()))} and mu in {sorted(map(float, ex.mu.unique()))} (`switching_exact.csv`, "
             "logs: the times overflow quickly)."]
    if len(sim):
        zs = {m: sim[sim.method == m].z.abs() for m in ("gillespie", "langevin-weak2")}
        lines.append(f"Simulated where >= {switching_settings(settings)['min_switches']} switches fit the budget "
                     f"({len(sim)} estimates, N up to {sim.N.max()}). |estimate - exact| / SE: Gillespie against the "
                     f"chain median {zs['gillespie'].median():.2f}, max {zs['gillespie'].max():.2f}; Langevin against "
                     f"the Fokker-Planck MFPT median {zs['langevin-weak2'].median():.2f}, max "
                     f"{zs['langevin-weak2'].max():.2f}. The Langevin passage times carry the O(dt^1/2) bias of "
                     "discretely monitored thresholds and reflected walls, largest at small N near mu = 4 where "
                     "a few steps' noise spans the distance between threshold, saddle and wall (dt = "
                     f"{switching_settings(settings)['dt_relax']:g} relaxation times here). Kolmogorov-Smirnov "
                     f"against exp(-t/T_exact): smallest p-value {sim.ks_pvalue.min():.3g} (the residence time "
                     "includes a relaxation into the well, so the law is exponential only for rare switching).")
    for r in growth.itertuples():
        lines.append(f"- mu = {r.mu:g}: the Langevin equation underestimates the switching time by a factor "
                     f"{r.miss_at_largest_N:.3g} at N = {r.largest_N}; ln(T_chain/T_FP) grows with slope "
                     f"{r.slope:.4g} per disc, against dS - dS_FP = {r.dS_minus_dS_fp:.4g} predicted.")
    last = ex.groupby("mu").tail(1)
    kw = ", ".join(f"mu = {r.mu:g}: Kramers/FP = {math.exp(r.log_T_kramers - r.log_T_fp):.3f}, "
                   f"WKB/chain = {math.exp(r.log_T_wkb - r.log_T_chain):.3f}" for r in last.itertuples())
    lines.append(f"Asymptotics at the largest N ({kw}): WKB = Kramers x exp(N (dS - dS_FP)), see the module "
                 "docstring.")
    return files, "\n".join(lines)
