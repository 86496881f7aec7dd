"""The ``switching`` scene: mean first-passage times between the two states.

For the simplified model at several mu and N: the exact chain MFPT between the
hysteresis thresholds +-eps_in (``reduced.chain.exact.log_mfpt``), the Fokker-Planck MFPT of the
Langevin equation (``log_fp_mfpt``), Kramers' formula (``log_kramers_mfpt``, well to the
other well) and the master-equation WKB estimate. Simulations (Gillespie SSA for the
chain, the weak order 2 Langevin scheme for the diffusion) where enough switches fit into
the scene's budget, with standard errors; the residence-time distribution against an
exponential; the factor T_chain / T_FP by which the Langevin equation misses the exact
MFPT, and its growth exp(N (dS - dS_FP)) (docs/physics.md, 'Switching').

Tables (all times in the model's units, 1/F0):

``switching_exact.csv``, one row per (mu, N): ``eps_in`` (= fraction * eps*, the
hysteresis thresholds +-eps_in); ``dS``, ``dS_fp`` (barriers per disc, chain and
Fokker-Planck); ``log_mfpt_chain``, ln of the chain's exact MFPT from n_left = n_hi to
n_left <= n_lo (``threshold_counts(N, eps_in)``: n_hi the smallest count with
eps >= eps_in, n_lo = N - n_hi), the mean completed residence time of the SSA;
``log_mfpt_fp``, ln of the Fokker-Planck MFPT from eps = +eps_in to eps <= -eps_in, that
of the Langevin equation; ``log_mfpt_kramers``, ln of Kramers' MFPT of the diffusion from
the well +eps* to the other well; ``log_mfpt_wkb``, ln of the WKB MFPT of the chain from
the well to the other well; ``log_miss`` = log_mfpt_chain - log_mfpt_fp.

``switching_sim.csv``, one row per simulated (N, mu, method): ``mfpt`` and ``mfpt_se``,
the mean of the completed residence times between the thresholds of the row's
``switching_exact.csv`` row (a residence runs from an entry into one state, eps >= +eps_in
or eps <= -eps_in, to the entry into the other; both states pooled) and
its standard error; ``residences``, their number; ``mfpt_exact``, the exact MFPT between
those thresholds of the simulated dynamics (``exp(log_mfpt_chain)`` for "gillespie",
``exp(log_mfpt_fp)`` for "langevin-weak2"); ``z = (mfpt - mfpt_exact) / mfpt_se``;
``ks_stat``, ``ks_pvalue``, Kolmogorov-Smirnov of the residence times against
exp(-t / mfpt_exact); ``t_observed``, simulated time over all replicas; ``cpu_time``.

``switching_miss_growth.csv``, one row per mu: ``slope`` of log_miss against N over the
larger half of the N, beside ``dS_minus_dS_fp``; ``miss_at_largest_N`` =
exp(log_miss) at ``largest_N``.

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
from scipy import stats

from reduced.chain import exact, gillespie, langevin
from reduced.chain.exact.asymptotics import hysteresis_threshold
from reduced.core.switching import mean_first_passage_time, residences_of, threshold_counts
from reduced.theory.models import SimplifiedFlux

from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from .common import relaxation_time

register_section("switching", {
    "N": Field("list", [10, 20, 30, 40, 60, 80, 120, 160, 240, 320], "N of the table", item=Field("int", lo=4, hi=10**7)),
    "mu": Field("list", [4.5, 5.0, 6.0], "mu of the table (above the pitchfork)", item=Field("float", lo=4.0, lo_open=True)),
    "fraction": positive_float(0.5, "hysteresis thresholds at +-fraction * eps*", hi=0.95),
    "target_switches": Field("int", 400, "switches a simulation aims at", lo=2),
    "min_switches": Field("int", 50, "fewest switches for a simulated estimate", lo=2),
    "max_events": positive_float(4e8, "event budget of one Gillespie estimate"),
    "max_steps": positive_float(4e8, "step budget of one Langevin estimate"),
    "n_replicas": Field("int", 1, "replicas per simulated point", lo=1, hi=1000),
    "dt_relax": positive_float(0.025, "Langevin time step, in relaxation times", hi=0.5),
    "seed": seed_field(7),
}, "mean first-passage times between the states against N: exact chain, Fokker-Planck, Kramers, WKB, "
   "simulations")


def exact_row(N, mu, fraction):
    """All reference MFPTs at one point, as logs (they overflow quickly): the columns of
    ``switching_exact.csv`` (module docstring)."""
    m = SimplifiedFlux(N, mu)
    eps_in = hysteresis_threshold(m, fraction)
    lo, hi = threshold_counts(N, eps_in)
    dS, dS_fp = exact.wkb_barrier(m), exact.fp_barrier(m)
    log_k = exact.log_kramers_mfpt(m, "other_well")
    row = dict(N=N, mu=mu, eps_in=eps_in, dS=dS, dS_fp=dS_fp,
               log_mfpt_chain=exact.log_mfpt(m, hi, lo), log_mfpt_fp=exact.log_fp_mfpt(m, eps_in, -eps_in),
               log_mfpt_kramers=log_k, log_mfpt_wkb=log_k + N * (dS - dS_fp))
    row["log_miss"] = row["log_mfpt_chain"] - row["log_mfpt_fp"]
    return row


@stage("switching_exact", reads=("switching.N", "switching.mu", "switching.fraction"))
def _switching_exact(settings, deps, ctx):
    v = settings["switching"]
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
    v = settings["switching"]
    R = v["n_replicas"]
    rows, residences = [], {}
    for k, ex in enumerate(deps["switching_exact"].itertuples()):
        m = SimplifiedFlux(ex.N, ex.mu)
        tau, _ = relaxation_time(m)
        T_chain, T_fp = math.exp(ex.log_mfpt_chain), math.exp(ex.log_mfpt_fp)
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
            # both states pooled, the upper one's residences first (as ``mfpt_estimate``)
            res = residences_of(r.switching)
            times = np.concatenate([res.times(state=s) for s in (1, -1)])
            if times.size < v["min_switches"]:  # too few for an honest standard error
                continue
            fp = mean_first_passage_time(times)
            est, se, count = fp.mfpt, fp.stderr, fp.count
            ks = stats.kstest(times, "expon", args=(0.0, exact_own))
            rows.append(dict(N=ex.N, mu=ex.mu, method=method, mfpt=est, mfpt_se=se, residences=count,
                             mfpt_exact=exact_own, z=(est - exact_own) / se, ks_stat=ks.statistic,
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


@stage("switching_growth", needs=("switching_exact",))
def _switching_growth(settings, deps, ctx):
    return miss_growth(deps["switching_exact"])
