"""Stages and outputs of the rare-switching scene: forward flux sampling
(``reduced.rare``) of the mean first-passage time between the two asymmetric
states, against the exact chain value (``reduced.chain.exact.mfpt``) and the Fokker-Planck
value of the Langevin equation (``reduced.chain.exact.fp_mfpt``), for the simplified and the
hydrodynamic flux models, with its error against run time beside brute-force
Gillespie simulation (``reduced.chain.gillespie``) where that is feasible.

The first passage is from n_A = N - n_B to n_B = round(N (1/2 + eps*)) for the chain
(so that ``exact.mfpt(model, n_A, n_B)`` is the reference) and from -eps* to +eps* for
the Langevin equation; eps* is the exact stable root (``switching.stable_asymmetry``).

Tables (times in the model's units):

``rare_mfpt.csv``, one row per state point and dynamics: ``log10_mfpt`` and
``log10_mfpt_se``, log10 of the FFS estimate of the MFPT from the start region to the
target region (chain: n_left <= n_A to n_left >= n_B; Langevin: eps <= -eps* to
eps >= +eps*) and its standard error; ``rel_se``, its relative standard error;
``log10_mfpt_exact_chain``, log10 of the chain's exact MFPT from n_left = n_A to n_B;
``log10_mfpt_exact_fp``, log10 of the Fokker-Planck MFPT from eps = -eps* to +eps*;
``z = (T / T_exact - 1) / rel_se`` against the exact value of its dynamics.

``rare_error_vs_time.csv``, one row per effort: ``mfpt`` and ``stderr``, the chain's MFPT
from n_left = n_A to n_left >= n_B by FFS, or by brute-force SSA as the mean of the
completed residence times between the hysteresis entries n_left <= n_A and n_left >= n_B
(``reduced.core.switching.mfpt``); ``mfpt_exact``, the exact value; ``rel_error``,
``rel_se``: |mfpt / mfpt_exact - 1| and stderr / mfpt_exact.

``rare_particles_windowed.csv``: ``log10_mfpt``, log10 of the exact MFPT from n_left = nA to
n_left >= nB of the chain with windowed disc rates.
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from particles.rates import measured_flux_model
from reduced import rare
from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core.switching import mfpt, residences, residences_of
from reduced.theory.flux import HydroFlux
from reduced.theory.models import SimplifiedFlux

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from .theory import system_of

LN10 = math.log(10.0)
_COUNT = Field("int", lo=2, hi=10**7)
register_section("rare", {
    "simplified_N": Field("list", [50, 100, 200, 400], "N of the simplified model's points", item=_COUNT),
    "simplified_mu": Field("list", [5.0, 6.0, 8.0], "mu of the simplified model's points (above the pitchfork)",
                           item=Field("float", lo=4.0, lo_open=True)),
    "hydro_N": Field("list", [90, 180, 360], "N of the hydrodynamic points (width N / hydro_nbar)", item=_COUNT),
    "hydro_nbar": positive_float(225.0, "Nbar = N / W of the hydrodynamic points"),
    "h": positive_float(0.9, "slit height of the hydrodynamic points"),
    "n_replicas": Field("int", 16, "independent FFS replicas per point", lo=2, hi=100_000),
    "n_trials": Field("int", 0, "trials per interface; 0: chosen from the pilot", lo=0),
    "p_target": Field("float", 0.2, "target conditional probability per interface", lo=0.0, lo_open=True, hi=0.9),
    "langevin": Field("bool", True, "also run FFS on the Langevin equation"),
    "langevin_lambda_dt": Field("float", 0.005, "Langevin step in units of the relaxation time at eps*", lo=0.0,
                                lo_open=True, hi=0.5),
    "langevin_max_N": Field("int", 200, "largest N given to the Langevin FFS", lo=0),
    "langevin_max_mu": Field("float", 6.5, "largest mu given to the Langevin FFS", lo=0.0),
    "wp_N": Field("int", 30, "N of the error-against-time comparison", lo=4),
    "wp_mu": Field("float", 6.0, "mu of the error-against-time comparison", lo=4.0, lo_open=True),
    "wp_replicas": Field("int", 8, "FFS replicas of each error-against-time point", lo=2),
    "wp_trials": Field("list", [50, 100, 200, 400, 800, 1600], "FFS trials per interface, one point each", item=_COUNT),
    "wp_t_end": Field("list", [3e4, 1e5, 3e5, 1e6, 3e6], "brute-force SSA run lengths, one point each",
                      item=positive_float(None)),
    "seed": seed_field(7),
}, "forward flux sampling of rare switching against exact values")


def _models(settings, rs):
    """(label, model, mu) for every state point of the scene."""
    out = [("simplified", SimplifiedFlux(N, float(mu)), float(mu))
           for mu in rs["simplified_mu"] for N in rs["simplified_N"]]
    s = system_of(settings)
    for N in rs["hydro_N"]:
        sN = dataclasses.replace(s, W=N / rs["hydro_nbar"])  # same Nbar, so the same mu
        out.append(("hydro", HydroFlux(sN, N, rs["h"]), float(sN.mu(rs["h"], rs["hydro_nbar"]))))
    return out


def _relaxation_rate(model, e):
    """|a'(eps*)| = F(N_l) * stiffness / N (``exact.FixedPoint``)."""
    fp = min((p for p in exact.fixed_points(model) if p.stable), key=lambda p: abs(p.eps - e))
    return float(np.exp(model.log_rate(model.N * (0.5 + e)))[()] * fp.stiffness / model.N)


def _point_task(args):
    label, model, mu, method, rs, seed = args
    e = stable_asymmetry(model)
    if e is None:
        return None
    N = model.N
    nB = int(round(N * (0.5 + e)))
    ref_chain = exact.log_mfpt(model, N - nB, nB)
    ref_fp = exact.log_fp_mfpt(model, -e, e)
    n_trials = rs["n_trials"] or "auto"
    if method == "chain":
        dyn, ref = rare.ChainDynamics(model), ref_chain
        dt = math.nan
    else:
        dt = rs["langevin_lambda_dt"] / _relaxation_rate(model, e)
        dyn, ref = rare.LangevinDynamics(model, dt, method="weak2"), ref_fp
    r = rare.splitting_mfpt(dyn, n_trials=n_trials, n_replicas=rs["n_replicas"], p_target=rs["p_target"],
                                 rng=seed, progress=False)
    return {"model": label, "N": N, "mu": mu, "eps_star": e, "dynamics": method, "dt": dt,
            "log10_mfpt": r.log_mfpt / LN10, "log10_mfpt_se": r.log_stderr / LN10, "rel_se": r.log_stderr,
            "log10_mfpt_exact_chain": ref_chain / LN10, "log10_mfpt_exact_fp": ref_fp / LN10,
            "z": (math.exp(r.log_mfpt - ref) - 1.0) / r.log_stderr if r.log_stderr > 0 else math.nan,
            "n_interfaces": r.interfaces.size, "n_trials": r.n_trials, "n_replicas": r.count,
            "trajectories": r.trajectories, "work": r.work, "cpu_time": r.cpu_time}


@stage("rare_mfpt", reads=("system", "rare"))
def _rare_mfpt(settings, deps, ctx):
    rs = settings["rare"]
    tasks = []
    for label, model, mu in _models(settings, rs):
        tasks.append((label, model, mu, "chain"))
        # at mu >= 6 eps* sits within a few well widths of the reflecting wall and the
        # integrators need lambda dt ~ 0.005 (at 0.02 the Langevin splitting is 0.3
        # decades above the Fokker-Planck value at N = 200, mu = 6, and 0.5 at N = 50,
        # mu = 8: time-step error, not the estimator; at 0.005 it agrees); mu = 8 and
        # large N cost many small steps, so by default mu <= 6.5
        if rs["langevin"] and model.N <= rs["langevin_max_N"] and mu <= rs["langevin_max_mu"]:
            tasks.append((label, model, mu, "langevin"))
    seeds = replica_seeds(rs["seed"], len(tasks))
    rows = ctx.map(_point_task, [t + (rs, s) for t, s in zip(tasks, seeds)])
    return pd.DataFrame([r for r in rows if r is not None])


def _wp_task(args):
    kind, model, nA, nB, x, seed, n_replicas = args
    if kind == "splitting":
        r = rare.splitting_mfpt(model, nA / model.N - 0.5, nB / model.N - 0.5, n_trials=int(x),
                                     n_replicas=n_replicas, rng=seed, progress=False)
        return r.mfpt, r.stderr, r.cpu_time, r.work
    # brute force with the package's SSA: hysteresis entries at n_A and n_B, so that each
    # residence is a first passage n_A -> n_B (or its mirror image, with the same law)
    gillespie.simulate(model, 1e-9, 1e-9, rng=0)  # load the compiled kernel outside the timing
    g = gillespie.simulate(model, float(x), float(x), n0=nA, rng=seed, eps_in=nB / model.N - 0.5)
    res = residences_of(g.switching)
    if res.times().size < 2:
        return math.nan, math.nan, g.cpu_time, int(g.events.sum())
    fp = mfpt(res)
    return fp.mfpt, fp.stderr, g.cpu_time, int(g.events.sum())


@stage("rare_error_vs_time", reads=("rare",))
def _rare_error_vs_time(settings, deps, ctx):
    rs = settings["rare"]
    m = SimplifiedFlux(rs["wp_N"], float(rs["wp_mu"]))
    e = stable_asymmetry(m)
    nB = int(round(m.N * (0.5 + e)))
    nA = m.N - nB
    ref = exact.mfpt(m, nA, nB)
    # splitting: n_trials per interface grows at a fixed number of replicas; brute force:
    # the simulated time grows
    tasks = [("splitting", x) for x in rs["wp_trials"]] + [("brute force SSA", x) for x in rs["wp_t_end"]]
    seeds = replica_seeds(rs["seed"] + 1, len(tasks))
    res = ctx.map(_wp_task, [(k, m, nA, nB, x, s, rs["wp_replicas"]) for (k, x), s in zip(tasks, seeds)])
    rows = [{"method": k, "effort": x, "mfpt": T, "stderr": se, "cpu_time": cpu, "work": w,
             "mfpt_exact": ref, "rel_error": abs(T / ref - 1.0), "rel_se": se / ref}
            for (k, x), (T, se, cpu, w) in zip(tasks, res)]
    return {"table": pd.DataFrame(rows), "N": m.N, "mu": m.mu, "nA": nA, "nB": nB, "mfpt_exact": ref}


# ----------------------------------------------------------------------------------
# the disc simulation: splitting on the event-driven engine against the hopping chain
# fed by the flux measured in the same engine
# ----------------------------------------------------------------------------------

register_section("rare_particles", {
    "enabled": Field("bool", True, "run this part (it needs minutes of disc simulation)"),
    "N": Field("int", 40, "discs", lo=8),
    "W": positive_float(0.2, "compartment width"),
    "h": positive_float(1.16, "slit height"),
    "t_warm": Field("float", 200.0, "simulated warm-up time", lo=0.0),
    "t_measure": positive_float(200000.0, "simulated time of the direct run"),
    "sample_dt": positive_float(0.2, "sampling interval of the direct run"),
    "check_dt": positive_float(0.2, "longest stretch an FFS trial runs between looks"),
    "decorrelation": positive_float(10.0, "simulated time between start states taken from the template"),
    "perturbation": Field("float", 1e-9, "relative velocity kick at every branching", lo=0.0),
    "n_trials": Field("int", 50, "FFS trials per interface", lo=2),
    "n_pilot": Field("int", 50, "pilot trials per interface", lo=10),
    "n_replicas": Field("int", 16, "FFS replicas", lo=2),
    "p_target": Field("float", 0.2, "target conditional probability per interface", lo=0.0, lo_open=True, hi=0.9),
    "windowed": Field("bool", True, "predict the MFPT from the exact chain with windowed disc rates "
                      "(the [windowed] section's windows)"),
    "predict_N": Field("list", [80], "further N (same Nbar and h) where only the windowed chain predicts the "
                       "MFPT", item=Field("int", lo=8, hi=2000), min_items=0),
    "seed": seed_field(11),
}, "forward flux sampling on the disc simulation near the transition")


def _disc_system(settings, ps):
    return dataclasses.replace(system_of(settings), W=ps["W"])


def _direct_disc_task(args):
    from particles import Simulation

    system, ps, seed = args
    N = ps["N"]
    sim = Simulation(system, N, ps["h"], rng=seed, T0=system.T_inf(N / system.W / 2), sample_dt=ps["sample_dt"])
    sim.run(t=max(ps["t_warm"], ps["sample_dt"]), progress=False)
    sim.reset_averages()
    t_start = sim.t
    import time
    c0 = time.process_time()
    sim.run(t=ps["t_measure"], progress=False)
    cpu = time.process_time() - c0
    d = sim.eps
    d = d[d.t >= t_start]
    hist = np.bincount(d.n_left.to_numpy(), minlength=N + 1)
    return {"crossings": sim.crossings(), "hist": hist, "t": d.t.to_numpy(), "eps": d.eps.to_numpy(),
            "cpu_time": cpu, "pairs": sim.counts["pair"]}


def _ffs_disc_task(args):
    from particles import Simulation
    from particles.dynamics import ParticleDynamics

    system, ps, nA, nB, seed = args
    N = ps["N"]
    s_sim, s_ffs = seed.spawn(2)
    sim = Simulation(system, N, ps["h"], rng=s_sim, T0=system.T_inf(N / system.W / 2), sample_dt=0.0)
    sim.run(t=max(ps["t_warm"], 1.0), progress=False)
    dyn = ParticleDynamics(sim, ps["check_dt"], decorrelation=ps["decorrelation"], perturbation=ps["perturbation"])
    r = rare.splitting_mfpt(dyn, nA / N - 0.5, nB / N - 0.5, n_trials=ps["n_trials"], n_pilot=ps["n_pilot"],
                                 n_replicas=ps["n_replicas"], p_target=ps["p_target"], rng=s_ffs, progress=False)
    return {"mfpt": r.mfpt, "stderr": r.stderr, "rel_se": r.rel_stderr, "interfaces": r.interfaces * N + N / 2,
            "p_cond": r.p_cond, "cpu_time": r.cpu_time, "pairs": r.work, "trajectories": r.trajectories,
            "replicas": r.count}


def windowed_predictions(settings, ctx, system, N, nA, nB):
    """The exact chain with windowed disc rates: its MFPT from n_left = nA to n_left >= nB (the
    FFS states) at this N, and between its own stable states at the further N of
    ``predict_N`` (same Nbar and h), where direct runs and FFS on the discs do not reach."""
    from particles.rates import windowed_model

    from .windowed import measure_rates

    ps, w = settings["rare_particles"], settings["windowed"]
    nbar = N / system.W
    points = [(N, system)] + [(M, dataclasses.replace(system, W=M / nbar)) for M in ps["predict_N"]]
    rows = []
    for k, (M, sys_M) in enumerate(points):
        m = measure_rates(ctx, sys_M, M, [ps["h"]], w, [ps["seed"], 100 + k])
        cpu, pairs = m.cpu_time[ps["h"]], m.pair_collisions
        model = windowed_model(m.tables[ps["h"]], M)
        if M == N:
            a, b = nA, nB
        else:
            e = stable_asymmetry(model)
            if e is None:
                rows.append(dict(N=M, W=sys_M.W, nA=np.nan, nB=np.nan, log10_mfpt=np.nan, cpu_time=cpu,
                                 pair_collisions=pairs, note="the windowed chain is monostable here"))
                continue
            b = int(round(M * (0.5 + e)))
            a = M - b
        rows.append(dict(N=M, W=sys_M.W, nA=a, nB=b, log10_mfpt=exact.log_mfpt(model, a, b) / LN10,
                         cpu_time=cpu, pair_collisions=pairs, note=""))
    return pd.DataFrame(rows)


@stage("rare_particles", reads=("system", "rare_particles", "windowed"))
def _rare_particles(settings, deps, ctx):
    ps = settings["rare_particles"]
    if not ps["enabled"]:
        return None
    system = _disc_system(settings, ps)
    N = ps["N"]
    seeds = replica_seeds(ps["seed"], 2)
    # the hydrodynamic chain fixes the states: A and B at -+eps* on the grid
    hydro = HydroFlux(system, N, ps["h"])
    e = stable_asymmetry(hydro)
    if e is None:
        raise ValueError(f"rare_particles: the hydrodynamic model is monostable at N = {N}, W = {ps['W']}, "
                         f"h = {ps['h']}; raise h")
    nB = int(round(N * (0.5 + e)))
    nA = N - nB
    direct, ffs = ctx.map(_run_disc_task, [("direct", (system, ps, seeds[0])),
                                           ("ffs", (system, ps, nA, nB, seeds[1]))])
    flux, measured = measured_flux_model(direct["crossings"], N)
    # residences between the entries n_left <= nA and n_left >= nB, compared in counts: in
    # eps, nA / N - 1/2 <= -(nB / N - 1/2) fails by an ulp for some nB (N = 40: nB = 22,
    # 27, 32, 37), which would miss the entries at nA
    n_left = np.rint((direct["eps"] + 0.5) * N)  # inverts eps = n_left / N - 1/2 exactly
    res = residences(n_left, direct["t"], nA, nB, bounds=(0, N))
    fp = mfpt(res) if res.times().size >= 2 else None
    windowed = windowed_predictions(settings, ctx, system, N, nA, nB) if ps["windowed"] else None
    return {"N": N, "W": ps["W"], "h": ps["h"], "nA": nA, "nB": nB, "eps_star_hydro": e, "windowed": windowed,
            "mu": system.mu(ps["h"], N / system.W),
            "mfpt_chain_measured": math.exp(exact.log_mfpt(flux, nA, nB)),
            "mfpt_chain_hydro": math.exp(exact.log_mfpt(hydro, nA, nB)),
            "direct_passages": int(res.times().size), "direct_mfpt": None if fp is None else fp.mfpt,
            "direct_stderr": None if fp is None else fp.stderr, "direct_time": ps["t_measure"],
            "direct_cpu": direct["cpu_time"], "hist": direct["hist"], "measured": measured,
            "hydro_logF": hydro.log_rate(np.arange(N + 1, dtype=float)), "ffs": ffs}


def _run_disc_task(job):
    kind, args = job
    return _direct_disc_task(args) if kind == "direct" else _ffs_disc_task(args)


