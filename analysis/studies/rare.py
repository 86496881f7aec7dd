"""Stages and outputs of the rare-switching scene: forward flux sampling
(``reduced.splitting``) of the mean first-passage time between the two asymmetric
states, against the exact chain value (``reduced.exact.mfpt``) and the Fokker-Planck
value of the Langevin equation (``reduced.exact.fp_mfpt``), for the simplified and the
hydrodynamic flux models, with its error against run time beside brute-force
Gillespie simulation (``reduced.gillespie``) where that is feasible.

The first passage is from n_A = N - n_B to n_B = round(N (1/2 + eps*)) for the chain
(so that ``exact.mfpt(model, n_A, n_B)`` is the reference) and from -eps* to +eps* for
the Langevin equation; eps* is the exact stable root (``switching.stable_asymmetry``).
"""

import dataclasses
import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from reduced import exact, gillespie, splitting
from reduced.flux import HydroFlux
from reduced.models import SimplifiedFlux
from reduced.switching import mean_first_passage_time, residence_times, stable_asymmetry

from ..executors import replica_seeds
from ..report import save_figure
from ..scene import POS, SEED, Field, register_section
from ..stages import output, stage
from .theory import system_of

LN10 = math.log(10.0)
DEFAULTS = dict(simplified_N=[50, 100, 200, 400], simplified_mu=[5.0, 6.0, 8.0], hydro_N=[90, 180, 360],
                hydro_nbar=225.0, h=0.9, n_replicas=16, n_trials=0, p_target=0.2, langevin=True,
                langevin_lambda_dt=0.005, langevin_max_N=200, langevin_max_mu=6.5, wp_N=30, wp_mu=6.0,
                wp_replicas=8, wp_trials=[50, 100, 200, 400, 800, 1600], wp_t_end=[3e4, 1e5, 3e5, 1e6, 3e6],
                seed=7)
register_section("rare", {
    "simplified_N": Field("list"), "simplified_mu": Field("list"), "hydro_N": Field("list"),
    "hydro_nbar": Field("float", **POS), "h": Field("float", **POS), "n_replicas": Field("int", lo=2),
    "n_trials": Field("int", lo=0), "p_target": Field("float", lo=0.0, lo_open=True, hi=0.9),
    "langevin": Field("bool"), "langevin_lambda_dt": Field("float", lo=0.0, lo_open=True, hi=0.5),
    "langevin_max_N": Field("int", lo=0), "langevin_max_mu": Field("float", lo=0.0), "wp_N": Field("int", lo=4), "wp_mu": Field("float", lo=4.0, lo_open=True),
    "wp_replicas": Field("int", lo=2), "wp_trials": Field("list"), "wp_t_end": Field("list"), "seed": SEED})


def rare_settings(settings):
    rs = DEFAULTS | settings.get("rare", {})
    for key in ("simplified_N", "hydro_N", "wp_trials"):
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in rs[key]):
            raise ValueError(f"rare.{key} must be a list of integers >= 2, got {rs[key]!r}")
    for key in ("simplified_mu", "wp_t_end"):
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in rs[key]):
            raise ValueError(f"rare.{key} must be a list of positive numbers, got {rs[key]!r}")
    if any(mu <= 4.0 for mu in rs["simplified_mu"]):
        raise ValueError(f"rare.simplified_mu must lie above the pitchfork mu = 4, got {rs['simplified_mu']!r}")
    return rs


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
        dyn, ref = splitting.ChainDynamics(model), ref_chain
        dt = math.nan
    else:
        dt = rs["langevin_lambda_dt"] / _relaxation_rate(model, e)
        dyn, ref = splitting.LangevinDynamics(model, dt, method="weak2"), ref_fp
    r = splitting.splitting_mfpt(dyn, n_trials=n_trials, n_replicas=rs["n_replicas"], p_target=rs["p_target"],
                                 rng=seed, progress=False)
    return {"model": label, "N": N, "mu": mu, "eps_star": e, "dynamics": method, "dt": dt,
            "log10_T": r.log_mfpt / LN10, "log10_T_se": r.log_stderr / LN10, "rel_se": r.log_stderr,
            "log10_exact_chain": ref_chain / LN10, "log10_exact_fp": ref_fp / LN10,
            "z": (math.exp(r.log_mfpt - ref) - 1.0) / r.log_stderr if r.log_stderr > 0 else math.nan,
            "n_interfaces": r.interfaces.size, "n_trials": r.n_trials, "n_replicas": r.count,
            "trajectories": r.trajectories, "work": r.work, "cpu_time": r.cpu_time}


@stage("rare_mfpt", reads=("system", "rare"), version=3)
def _rare_mfpt(settings, deps, ctx):
    rs = rare_settings(settings)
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
        r = splitting.splitting_mfpt(model, nA / model.N - 0.5, nB / model.N - 0.5, n_trials=int(x),
                                     n_replicas=n_replicas, rng=seed, progress=False)
        return r.mfpt, r.stderr, r.cpu_time, r.work
    # brute force with the package's SSA: hysteresis entries at n_A and n_B, so that each
    # residence is a first passage n_A -> n_B (or its mirror image, with the same law)
    gillespie.simulate(model, 1e-9, 1e-9, rng=0)  # load the compiled kernel outside the timing
    g = gillespie.simulate(model, float(x), float(x), n0=nA, rng=seed, eps_in=nB / model.N - 0.5)
    times = residence_times(g.switching)
    if times.size < 2:
        return math.nan, math.nan, g.cpu_time, int(g.events.sum())
    fp = mean_first_passage_time(times)
    return fp.mfpt, fp.stderr, g.cpu_time, int(g.events.sum())


@stage("rare_error_vs_time", reads=("rare",), version=2)
def _rare_error_vs_time(settings, deps, ctx):
    rs = rare_settings(settings)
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
             "exact": ref, "rel_error": abs(T / ref - 1.0), "rel_se": se / ref}
            for (k, x), (T, se, cpu, w) in zip(tasks, res)]
    return {"table": pd.DataFrame(rows), "N": m.N, "mu": m.mu, "nA": nA, "nB": nB, "exact": ref}


def _figure(tab, wp):
    fig = Figure(figsize=(12.0, 3.6), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for (model, dyn), g in tab.groupby(["model", "dynamics"]):
        ref = g.log10_exact_chain if dyn == "chain" else g.log10_exact_fp
        a.plot(ref, g.z, "o" if dyn == "chain" else "s", ms=4, label=f"{model}, {dyn}")
    for y in (-3, 3):
        a.axhline(y, color="0.6", lw=0.8, ls=":")
    a.axhline(0.0, color="0.5", lw=0.8)
    a.set_xlabel("log10 exact MFPT (chain, or Fokker-Planck for Langevin)")
    a.set_ylabel("z = (T / T_exact - 1) / SE")
    a.legend(fontsize=7)
    ch = tab[tab.dynamics == "chain"].sort_values("log10_exact_chain")
    b.plot(ch.log10_exact_chain, ch.log10_T - ch.log10_exact_chain, "o", ms=4, label="FFS, chain")
    b.plot(ch.log10_exact_chain, ch.log10_exact_fp - ch.log10_exact_chain, "k+", ms=7,
           label="Fokker-Planck (exact)")
    lv = tab[tab.dynamics == "langevin"]
    b.plot(lv.log10_exact_chain, lv.log10_T - lv.log10_exact_chain, "s", mfc="none", ms=6, label="FFS, Langevin")
    b.axhline(0.0, color="0.5", lw=0.8)
    b.set_xlabel("log10 exact chain MFPT")
    b.set_ylabel("log10 (T / T_chain)")
    b.legend(fontsize=7)
    t = wp["table"]
    for k, g in t.groupby("method"):
        g = g[np.isfinite(g.mfpt)].sort_values("cpu_time")
        line, = c.loglog(g.cpu_time, g.rel_error, "o", label=f"{k}: |error|")
        c.loglog(g.cpu_time, g.rel_se, "--", color=line.get_color(), label=f"{k}: reported SE")
    c.set_xlabel("CPU time (s)")
    c.set_ylabel("relative error of the MFPT")
    c.set_title(f"simplified N = {wp['N']}, mu = {wp['mu']:g}: T = {wp['exact']:.3g}", fontsize=9)
    c.legend(fontsize=7)
    return fig


@output("rare_switching", needs=("rare_mfpt", "rare_error_vs_time"),
        doc="splitting (FFS) mean first-passage times against the exact chain and Fokker-Planck values, "
            "and error against run time beside brute-force SSA")
def _write_rare(values, out, settings):
    tab = values["rare_mfpt"]
    wp = values["rare_error_vs_time"]
    tab.to_csv(out / "rare_mfpt.csv", index=False)
    wp["table"].to_csv(out / "rare_error_vs_time.csv", index=False)
    files = ["rare_mfpt.csv", "rare_error_vs_time.csv"] + [p.name for p in save_figure(_figure(tab, wp), out, "rare_switching")]
    ch = tab[tab.dynamics == "chain"]
    lv = tab[tab.dynamics == "langevin"]
    text = (f"Forward flux sampling of the chain at {len(ch)} state points, exact MFPT from "
            f"1e{ch.log10_exact_chain.min():.1f} to 1e{ch.log10_exact_chain.max():.1f}: largest |z| = "
            f"{np.nanmax(np.abs(ch.z)):.2f} (z = (T/T_exact - 1)/SE), relative SE "
            f"{ch.rel_se.min():.3f}-{ch.rel_se.max():.3f}, CPU {ch.cpu_time.sum():.1f} s in all "
            f"(largest {ch.cpu_time.max():.1f} s).")
    gap = ch.log10_exact_fp - ch.log10_exact_chain
    if len(lv):
        text += (f" Langevin equation (weak order 2) at {len(lv)} points against its Fokker-Planck value: largest "
                 f"|z| = {np.nanmax(np.abs(lv.z)):.2f}.")
    text += (f" The exact Fokker-Planck MFPT differs from the chain's by {gap.max():+.1f} to {gap.min():+.1f} "
             f"decades over the grid (the Langevin equation's wrong barrier, NOTES.md).")
    t = wp["table"]
    text += (f" Error against run time at N = {wp['N']}, mu = {wp['mu']:g} (T = {wp['exact']:.3g}): "
             + "; ".join(f"{k} best {g.rel_error.min():.3f} in {g.loc[g.rel_error.idxmin(), 'cpu_time']:.2f} s"
                         for k, g in t[np.isfinite(t.mfpt)].groupby("method")) + ".")
    return files, text


# ----------------------------------------------------------------------------------
# the disc simulation: splitting on the event-driven engine against the hopping chain
# fed by the flux measured in the same engine
# ----------------------------------------------------------------------------------

P_DEFAULTS = dict(enabled=True, N=40, W=0.2, h=1.16, t_warm=200.0, t_measure=200000.0, sample_dt=0.2,
                  check_dt=0.2, decorrelation=10.0, perturbation=1e-9, n_trials=50, n_pilot=50,
                  n_replicas=16, p_target=0.2, seed=11)
register_section("rare_particles", {
    "enabled": Field("bool"), "N": Field("int", lo=8), "W": Field("float", **POS), "h": Field("float", **POS),
    "t_warm": Field("float", lo=0.0), "t_measure": Field("float", **POS), "sample_dt": Field("float", **POS),
    "check_dt": Field("float", **POS), "decorrelation": Field("float", **POS), "perturbation": Field("float", lo=0.0),
    "n_trials": Field("int", lo=2), "n_pilot": Field("int", lo=10), "n_replicas": Field("int", lo=2),
    "p_target": Field("float", lo=0.0, lo_open=True, hi=0.9), "seed": SEED})


def _disc_system(settings, ps):
    return dataclasses.replace(system_of(settings), W=ps["W"])


def measured_flux_model(crossings, N):
    """``TabulatedFlux`` from ``Simulation.crossings()`` (the pooled "both" rows with at
    least one crossing). Occupations the run never emitted from are filled by linear
    extrapolation of ln F in N_side from the nearest three measured points: the chain
    needs a rate in every state, and unvisited states carry no weight in the passage."""
    from reduced.models import TabulatedFlux

    b = crossings[(crossings.side == "both") & (crossings.crossings > 0)]
    n, lF = b.N_side.to_numpy(float), np.log(b.F.to_numpy(float))
    if n.size < 3:
        raise ValueError("too few measured occupations for a flux table")
    if n.max() < N:
        k = np.polyfit(n[-3:], lF[-3:], 1)
        extra = np.arange(n.max() + 1, N + 1, dtype=float)
        n, lF = np.concatenate([n, extra]), np.concatenate([lF, np.polyval(k, extra)])
    return TabulatedFlux(N, n, np.exp(lF)), b


def _direct_disc_task(args):
    from particles import Simulation
    from reduced.switching import switching_times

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
    hist = np.bincount(d.N_left.to_numpy(), minlength=N + 1)
    return {"crossings": sim.crossings(), "hist": hist, "t": d.t.to_numpy(), "eps": d.eps.to_numpy(),
            "cpu_time": cpu, "pairs": sim.counts["pair"]}


def _ffs_disc_task(args):
    from particles import Simulation
    from reduced.splitting_particles import ParticleDynamics

    system, ps, nA, nB, seed = args
    N = ps["N"]
    s_sim, s_ffs = seed.spawn(2)
    sim = Simulation(system, N, ps["h"], rng=s_sim, T0=system.T_inf(N / system.W / 2), sample_dt=0.0)
    sim.run(t=max(ps["t_warm"], 1.0), progress=False)
    dyn = ParticleDynamics(sim, ps["check_dt"], decorrelation=ps["decorrelation"], perturbation=ps["perturbation"])
    r = splitting.splitting_mfpt(dyn, nA / N - 0.5, nB / N - 0.5, n_trials=ps["n_trials"], n_pilot=ps["n_pilot"],
                                 n_replicas=ps["n_replicas"], p_target=ps["p_target"], rng=s_ffs, progress=False)
    return {"mfpt": r.mfpt, "stderr": r.stderr, "rel_se": r.rel_stderr, "interfaces": r.interfaces * N + N / 2,
            "p_cond": r.p_cond, "cpu_time": r.cpu_time, "pairs": r.work, "trajectories": r.trajectories,
            "replicas": r.count}


@stage("rare_particles", reads=("system", "rare_particles"), version=4)  # 4: trials stop on the crossing event
def _rare_particles(settings, deps, ctx):
    from reduced.switching import switching_times

    ps = P_DEFAULTS | settings.get("rare_particles", {})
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
    rt = residence_times(switching_times(direct["eps"], direct["t"], nB / N - 0.5))
    fp = mean_first_passage_time(rt) if rt.size >= 2 else None
    return {"N": N, "W": ps["W"], "h": ps["h"], "nA": nA, "nB": nB, "eps_star_hydro": e,
            "mu": system.mu(ps["h"], N / system.W),
            "T_chain_measured": math.exp(exact.log_mfpt(flux, nA, nB)),
            "T_chain_hydro": math.exp(exact.log_mfpt(hydro, nA, nB)),
            "direct_passages": int(rt.size), "direct_mfpt": None if fp is None else fp.mfpt,
            "direct_stderr": None if fp is None else fp.stderr, "direct_time": ps["t_measure"],
            "direct_cpu": direct["cpu_time"], "hist": direct["hist"], "measured": measured,
            "hydro_logF": hydro.log_rate(np.arange(N + 1, dtype=float)), "ffs": ffs}


def _run_disc_task(job):
    kind, args = job
    return _direct_disc_task(args) if kind == "direct" else _ffs_disc_task(args)


@output("rare_particles", needs=("rare_particles",),
        doc="splitting on the event-driven disc simulation near the transition, against the hopping chain "
            "fed by the flux measured in the same simulation")
def _write_rare_particles(values, out, settings):
    v = values["rare_particles"]
    if v is None:
        return [], "Disabled (rare_particles.enabled = false)."
    f = v["ffs"]
    rows = [{"estimate": "FFS on the disc simulation", "mfpt": f["mfpt"], "stderr": f["stderr"], "cpu_time": f["cpu_time"]},
            {"estimate": "direct disc simulation", "mfpt": v["direct_mfpt"], "stderr": v["direct_stderr"],
             "cpu_time": v["direct_cpu"]},
            {"estimate": "exact chain, measured flux", "mfpt": v["T_chain_measured"], "stderr": math.nan, "cpu_time": math.nan},
            {"estimate": "exact chain, hydrodynamic flux", "mfpt": v["T_chain_hydro"], "stderr": math.nan, "cpu_time": math.nan}]
    pd.DataFrame(rows).to_csv(out / "rare_particles.csv", index=False)
    v["measured"].to_csv(out / "rare_particles_flux.csv", index=False)
    N = v["N"]
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    m = v["measured"]
    a.errorbar(m.N_side, m.F, yerr=m.F_err, fmt=".", ms=3, label="measured (disc simulation)")
    n = np.arange(N + 1)
    a.semilogy(n[1:], np.exp(v["hydro_logF"][1:]), "k-", lw=0.8, label="hydrodynamic theory")
    a.set_xlabel("N_side")
    a.set_ylabel("slit flux F")
    a.legend(fontsize=7)
    b.bar(n / N - 0.5, v["hist"] / v["hist"].sum(), width=1.0 / N)
    for k in (v["nA"], v["nB"]):
        b.axvline(k / N - 0.5, color="r", lw=0.8)
    b.set_xlabel("eps")
    b.set_ylabel("fraction of samples")
    b.set_title(f"N = {N}, W = {v['W']}, h = {v['h']}: A, B at n = {v['nA']}, {v['nB']}", fontsize=9)
    files = ["rare_particles.csv", "rare_particles_flux.csv"] + [p.name for p in save_figure(fig, out, "rare_particles")]
    d = (f"{v['direct_mfpt']:.4g} +- {v['direct_stderr']:.2g} from {v['direct_passages']} passages"
         if v["direct_mfpt"] is not None else f"not measurable ({v['direct_passages']} passages in t = {v['direct_time']:g})")
    if v["direct_mfpt"] is not None:
        gap = f["mfpt"] - v["direct_mfpt"]
        err = math.hypot(f["stderr"], v["direct_stderr"])
        d += f"; FFS minus direct = {gap:.3g} +- {err:.2g} ({gap / err:+.1f} SE)"
    text = (f"N = {N} discs, W = {v['W']}, h = {v['h']} (simplified mu = {v['mu']:.2f}); first passage from n = {v['nA']} "
            f"to n = {v['nB']} (the hydrodynamic eps* = {v['eps_star_hydro']:.3f}). FFS on the disc simulation: "
            f"{f['mfpt']:.4g} +- {f['stderr']:.2g} ({f['replicas']} replicas, {f['trajectories']} trials, "
            f"{f['pairs']:.3g} pair collisions, {f['cpu_time']:.0f} s CPU; interfaces at n = "
            f"{', '.join(str(int(x)) for x in f['interfaces'])}). Direct disc simulation: {d} "
            f"({v['direct_cpu']:.0f} s CPU). Exact chain with the flux measured in the direct run: "
            f"{v['T_chain_measured']:.4g}; with the hydrodynamic flux: {v['T_chain_hydro']:.4g}. "
            f"The two simulation estimates measure the same engine; the chains are Markov in n, which the "
            f"disc system is not (its occupation histogram here has a central hump besides the two states, "
            f"and quick back-and-forth recrossings of the slit inflate the measured F), so their distance "
            f"from the simulation is the reduced model's error. Branching perturbs velocities by a relative "
            f"1e-9 at constant energy; siblings decorrelate within ~2 time units (reduced/splitting_particles.py).")
    return files, text
