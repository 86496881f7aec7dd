"""The memory of slit passages (issue 25): the discs' switching against the chain with
their own passage rates and against lag-time Markov models fitted on separate runs
(docs/physics.md, 'The memory of slit passages').

Section ``[memory_switching]``. Direct disc runs (``direct_replicas`` of ``direct_t``)
give the discs' MFPT between ``n_left <= lower`` and ``n_left >= upper`` (both directions
pooled), tau_int of eps and R(dt) (``reduced.core.estimators.slow_dynamics``), and the
passage rates of the exact chain compared with them. Separate runs (``fit_replicas`` of
``fit_t``) are the only input of the lag-time models (``reduced.core.msm``): the plain
model and the history-augmented estimate at each lag time of ``taus``, their errors a
bootstrap over ``pieces`` pieces of each fitting run.

``memory_switching.csv``: N, W, h, source, tau (the model's lag time; NaN for discs and
chain), mfpt, mfpt_se, tau_int, tau_int_se, R_2, R_8, R_32, R_128 (R at lags shorter than
a model's tau are NaN: the model has nothing to say there), count (residences).
"""

import dataclasses
import math
import time

import numpy as np
import pandas as pd

from particles.rates import measured_flux_model, passage_rate
from reduced.chain import exact
from reduced.core import msm
from reduced.core.estimators import LAG_TIMES, slow_dynamics

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from .theory import system_of

register_section("memory_switching", {
    "enabled": Field("bool", True, "run this part (it needs about 15 CPU-min of disc simulation)"),
    "N": Field("int", 40, "discs", lo=8),
    "W": positive_float(0.2, "compartment width"),
    "h": positive_float(1.16, "slit height"),
    "lower": Field("int", 4, "the lower state: n_left <= lower", lo=0),
    "upper": Field("int", 36, "the upper state: n_left >= upper", lo=1),
    "t_warm": Field("float", 200.0, "simulated warm-up time of every run", lo=0.0),
    "sample_dt": positive_float(0.5, "sampling interval of n_left"),
    "direct_replicas": Field("int", 10, "direct runs compared with", lo=2),
    "direct_t": positive_float(4e5, "simulated time of each direct run"),
    "fit_replicas": Field("int", 6, "separate runs the models are fitted on", lo=1),
    "fit_t": positive_float(2e5, "simulated time of each fitting run"),
    "taus": Field("list", [2.0, 8.0, 32.0, 128.0], "lag times of the models (whole multiples of sample_dt)",
                  item=positive_float(None)),
    "pieces": Field("int", 10, "pieces per fitting run for the bootstrap", lo=1),
    "resamples": Field("int", 30, "bootstrap resamples", lo=2),
    "seed": seed_field(25),
}, "the discs' switching against the chain and lag-time Markov models (the memory of slit passages)")


def _memory_disc_task(args):
    """One free disc run: n_left every sample_dt after the warm-up, its passage rate and
    the pooled ("both") rows of its crossings."""
    from particles import Simulation

    system, ms, t_run, seed = args
    N = ms["N"]
    sim = Simulation(system, N, ms["h"], rng=seed, T0=system.T_inf(N / system.W / 2), sample_dt=ms["sample_dt"])
    sim.run(t=max(ms["t_warm"], ms["sample_dt"]), progress=False)
    sim.reset_averages()
    t0, c0 = sim.t, time.process_time()
    sim.run(t=t_run, progress=False)
    cpu = time.process_time() - c0
    d = sim.eps
    cr = sim.crossings()
    both = cr[cr.side == "both"][["N_side", "crossings", "time"]].reset_index(drop=True)
    return {"n": d.n_left.to_numpy()[d.t.to_numpy() >= t0].astype(np.int64), "nu": passage_rate(cr), "both": both,
            "cpu_time": cpu}


def chain_of_runs(runs, N):
    """The exact chain with the runs' own passage rates, pooled over the runs."""
    df = pd.concat([r["both"] for r in runs]).groupby("N_side", as_index=False)[["crossings", "time"]].sum()
    df = df[df.crossings > 0].assign(side="both")
    df["F"] = df.crossings / df.time
    return measured_flux_model(df, N)[0]


def _row(ms, source, tau=math.nan, mfpt=math.nan, mfpt_se=math.nan, tau_int=math.nan, tau_int_se=math.nan, R=None,
         count=0):
    R = {} if R is None else R
    return {"N": ms["N"], "W": ms["W"], "h": ms["h"], "source": source, "tau": tau, "mfpt": mfpt, "mfpt_se": mfpt_se,
            "tau_int": tau_int, "tau_int_se": tau_int_se,
            **{f"R_{t:g}": R.get(t, math.nan) for t in LAG_TIMES}, "count": count}


def _model_rows(ms, fit, nu, rng):
    """The plain lag-time model and the history-augmented estimate at every tau."""
    N, lo, hi, dt = ms["N"], ms["lower"], ms["upper"], ms["sample_dt"]
    pieces = [q for x in fit for q in np.array_split(x, ms["pieces"])]
    rows = []
    for tau in ms["taus"]:
        lag = int(round(tau / dt))

        def plain(trajs):
            m = msm.markov_model(trajs, lag, dt)
            return 0.5 * (m.mfpt(hi, np.arange(lo + 1)) + m.mfpt(lo, np.arange(hi, N + 1)))

        def history(trajs):
            return float(np.mean(msm.history_mfpt(trajs, lag, (0, lo), (hi, N), dt)))

        m = msm.markov_model(fit, lag, dt)
        ks = [k for k in range(1, int(max(LAG_TIMES) / tau) + 1) if k * tau in LAG_TIMES]
        R = dict(zip([k * tau for k in ks], m.increment_ratio(nu, ks))) if ks else {}
        t1 = float(m.implied_timescales(1)[0])
        for name, f, r in (("lag-time MSM", plain, R), ("history-augmented MSM", history, {})):
            whole, se, _ = msm.bootstrap(pieces, f, ms["resamples"], rng=rng)
            rows.append({**_row(ms, f"memory: {name}", tau, whole, se, R=r), "implied_timescale": t1})
    return rows


def memory_table(ms, direct, fit, rng=None):
    """The table of ``memory_switching.csv`` from direct and fitting runs (dicts with
    ``n``, ``nu`` and ``both`` as :func:`_memory_disc_task` returns), and the fitting
    runs' own direct MFPT."""
    N, lo, hi, dt = ms["N"], ms["lower"], ms["upper"], ms["sample_dt"]
    sd = slow_dynamics([r["n"] for r in direct], dt, [r["nu"] for r in direct], N, lo, hi)
    p = sd.passage
    rows = [_row(ms, "discs direct", mfpt=p.mfpt, mfpt_se=p.stderr, tau_int=sd.tau_int, tau_int_se=sd.tau_int_se,
                 R=dict(zip(LAG_TIMES, sd.R)), count=p.count)]
    chain = chain_of_runs(direct, N)
    rows.append(_row(ms, "chain (disc rates)", mfpt=0.5 * (exact.mfpt(chain, hi, lo) + exact.mfpt(chain, lo, hi)),
                     tau_int=exact.integrated_autocorrelation_time(chain, "eps"),
                     R=dict(zip(LAG_TIMES, exact.increment_variance_ratio(chain, np.array(LAG_TIMES))))))
    fit_n = [r["n"] for r in fit]
    rows += _model_rows(ms, fit_n, float(np.mean([r["nu"] for r in fit])), np.random.default_rng(rng))
    fp = slow_dynamics(fit_n, dt, [r["nu"] for r in fit], N, lo, hi).passage
    return pd.DataFrame(rows), {"mfpt": fp.mfpt, "mfpt_se": fp.stderr, "count": fp.count}


@stage("memory_switching", reads=("system", "memory_switching"))
def _memory_switching(settings, deps, ctx):
    ms = settings["memory_switching"]
    if not ms["enabled"]:
        return None
    for t in ms["taus"]:
        if abs(t / ms["sample_dt"] - round(t / ms["sample_dt"])) > 1e-9:
            raise ValueError(f"memory_switching.taus: {t:g} is not a whole multiple of sample_dt = {ms['sample_dt']:g}")
    system = dataclasses.replace(system_of(settings), W=ms["W"])
    n_d, n_f = ms["direct_replicas"], ms["fit_replicas"]
    seeds = replica_seeds(ms["seed"], n_d + n_f + 1)
    jobs = [(system, ms, ms["direct_t"], s) for s in seeds[:n_d]] + [(system, ms, ms["fit_t"], s)
                                                                     for s in seeds[n_d:n_d + n_f]]
    runs = ctx.map(_memory_disc_task, jobs, desc="memory_switching")
    table, fit_direct = memory_table(ms, runs[:n_d], runs[n_d:], rng=seeds[-1])
    return {"table": table, "fit_direct": fit_direct,
            "cpu_direct": float(sum(r["cpu_time"] for r in runs[:n_d])),
            "cpu_fit": float(sum(r["cpu_time"] for r in runs[n_d:]))}
