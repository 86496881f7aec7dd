"""Stages and outputs built on the event-driven disc simulation: the paper's Fig. 2 (the
simulated column beside the theory), Fig. 3 (eps against h from the theories, the
hopping model and the discs, with a critical height from each), Fig. 4 (eps(t) of the
discs beside hopping-model and Langevin trajectories) and the three-way cross-check.

Each simulation is one task with its own seed (a child of the scene's SeedSequence),
run on the scene's executor. A finished task is stored in the cache and a running one
writes checkpoints, so an interrupted scene resumes where it stopped.

**Critical heights at finite N.** The theories' h_c is where the symmetric state loses
stability. For finite N we use the height at which the Binder cumulant
``U = 1 - <eps^4> / (3 <eps^2>^2)`` of eps crosses ``U* = 1 - Gamma(1/4)^2 / (12
Gamma(3/4)^2) = 0.2705``, its value for the critical law ``p ~ exp(-c x^4)`` of the
simplified model at mu = 4 (any c): U rises from about 0 (one Gaussian peak) to about 2/3
(two sharp peaks). It needs no switching: runs that stay in one state give the same
moments of eps^2 and eps^4. The hopping model's U(h) is exact (its stationary law); the
discs' is measured.
"""

import dataclasses
import math
import time

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy.special import gamma

from particles import Simulation
from reduced import exact, gillespie, langevin
from reduced.estimators import batch_means
from reduced.flux import HydroFlux, flux_table
from reduced.models import TabulatedFlux

from ..executors import replica_seeds
from ..figures import profiles_figure
from ..report import save_figure
from ..scene import POS, SEED, Field, register_section
from ..stages import load_result, output, stage, store_result, task_cache
from .theory import _profile_nbar, system_of

U_STAR = 1.0 - gamma(0.25) ** 2 / (12.0 * gamma(0.75) ** 2)

_RUN_FIELDS = {"N": Field("int", lo=2), "W": Field("float", **POS), "h": Field("float", **POS),
               "hs": Field("list"), "t_warmup": Field("float", lo=0.0), "t_run": Field("float", **POS),
               "n_replicas": Field("int", lo=1), "seed": SEED, "sample_dt": Field("float", **POS),
               "tc": Field("float", lo=0.0), "v_elastic": Field("float", lo=0.0)}
register_section("discs", _RUN_FIELDS)
register_section("disc_profile", {"t_warmup": Field("float", lo=0.0), "t_average": Field("float", **POS),
                                  "seed": SEED, "dz": Field("float", **POS)})
register_section("fig4", {"t_end": Field("float", **POS), "dt_sample": Field("float", **POS),
                          "dt": Field("float", **POS), "seed": SEED})

RUN_DEFAULTS = dict(N=360, h=0.9, t_warmup=500.0, t_run=5000.0, n_replicas=2, seed=7, sample_dt=1.0,
                    tc=1e-5, v_elastic=None)


def run_settings(settings):
    d = RUN_DEFAULTS | settings.get("discs", {})
    hs = d.get("hs", [d["h"]])
    for h in hs:
        if isinstance(h, bool) or not isinstance(h, (int, float)) or h <= 0:
            raise ValueError(f"discs.hs must hold heights > 0, got {h!r}")
    d["hs"] = [float(h) for h in hs]
    return d


def run_system(settings):
    """The system of the disc runs: the scene's, with ``discs.W`` if given."""
    s = system_of(settings)
    W = settings.get("discs", {}).get("W")
    return s if W is None else dataclasses.replace(s, W=W)


# -- one simulation ---------------------------------------------------------------------

def _disc_task(args):
    """Run one two-compartment simulation (resuming from its checkpoint if any)."""
    params, N, h, t_warmup, t_run, sample_dt, tc, v_elastic, seed, cache = args
    desc = {"system": params, "N": N, "h": h, "t_warmup": t_warmup, "t_run": t_run, "sample_dt": sample_dt,
            "tc": tc, "v_elastic": v_elastic, "seed": [seed.entropy, list(seed.spawn_key)]}
    done, ckpt = task_cache(cache, "disc-run", desc)
    hit = load_result(done)
    if hit is not None:
        return hit
    from reduced import System
    system = System(**params)
    c0 = time.process_time()
    sim = Simulation.load(ckpt) if ckpt is not None and ckpt.exists() else None
    if sim is None:
        kw = {} if v_elastic is None else {"v_elastic": v_elastic}
        sim = Simulation(system, N, h, rng=seed, tc=tc, sample_dt=sample_dt,
                         T0=system.T_inf(N / system.W / 2), **kw)
    if sim.t < t_warmup:
        sim.run(until=t_warmup, progress=False, checkpoint=ckpt)
        sim.reset_averages()
        if ckpt is not None:
            sim.save(ckpt)
    sim.run(until=t_warmup + t_run, progress=False, checkpoint=ckpt)
    eps = sim.eps
    result = {"h": h, "N": N, "t": eps.t.to_numpy(), "eps": eps.eps.to_numpy(), "crossings": sim.crossings(),
              "counts": dict(sim.counts), "info": sim.info, "cpu_time": time.process_time() - c0,
              "t_warmup": t_warmup}
    store_result(done, result)
    if ckpt is not None:
        ckpt.unlink(missing_ok=True)
    return result


def _run_all(settings, ctx, hs=None):
    d = run_settings(settings)
    s = run_system(settings)
    hs = d["hs"] if hs is None else hs
    seeds = replica_seeds(d["seed"], len(hs) * d["n_replicas"])
    args = [(s.params(), d["N"], h, d["t_warmup"], d["t_run"], d["sample_dt"], d["tc"], d["v_elastic"],
             seeds[i * d["n_replicas"] + k], ctx.cache)
            for i, h in enumerate(hs) for k in range(d["n_replicas"])]
    return ctx.map(_disc_task, args)


def eps_statistics(runs):
    """Pooled statistics of eps after the warm-up, with batch-means standard errors."""
    eps = np.array([r["eps"][r["t"] >= r["t_warmup"]] for r in runs])
    n_b = max(4, min(20, eps.shape[1] // 10))
    mean_abs, se_abs = batch_means(eps, "mean_abs", n_batches=n_b)
    m2, se2 = batch_means(eps, "second_moment", n_batches=n_b)
    blocks = np.array_split(eps, n_b, axis=1)
    U = [1.0 - np.mean(b**4) / (3.0 * np.mean(b**2) ** 2) for b in blocks]
    e2 = np.mean(eps**2)
    binder = 1.0 - np.mean(eps**4) / (3.0 * e2 * e2)
    a = np.abs(eps)
    folded = mean_abs > 3.0 * a.std()  # two separated states: fold them onto one
    within = batch_means(a if folded else eps, "well_std", n_batches=n_b)
    # integrated autocorrelation time of the same observable from the batch means:
    # SE(mean)^2 = 2 tau Var / (total time)
    obs = a if folded else eps
    dt = float(np.median(np.diff(runs[0]["t"])))
    bm = np.array([b.mean() for b in np.array_split(obs, n_b, axis=1)])
    tau = (bm.var(ddof=1) / n_b) * obs.size * dt / (2.0 * obs.var())
    return dict(mean_abs=mean_abs, mean_abs_se=se_abs, second=m2, second_se=se2, binder=binder,
                binder_se=float(np.std(U, ddof=1) / math.sqrt(n_b)), std_within=within[0],
                std_within_se=within[1], folded=bool(folded), samples=int(eps.size),
                tau_int=float(tau), tau_int_rel_se=math.sqrt(2.0 / (n_b - 1)),
                cpu_time=float(sum(r["cpu_time"] for r in runs)),
                pair_collisions=int(sum(r["counts"]["pair"] for r in runs)))


def measured_flux(runs, min_crossings=20):
    """Pooled measured F(N_side) (both sides) with Poisson errors, states with at least
    ``min_crossings`` crossings."""
    df = pd.concat([r["crossings"] for r in runs])
    df = df[df.side == "both"].groupby("N_side", as_index=False)[["crossings", "time"]].sum()
    df = df[df.crossings >= min_crossings]
    df["F"] = df.crossings / df.time
    df["F_err"] = np.sqrt(df.crossings) / df.time
    return df


def window_chain_statistics(flux, N):
    """Stationary <|eps|> and within-state std of the hopping chain fed by a measured
    flux, restricted to the window of states whose rates were both measured (reflecting
    at its ends): detailed balance pi(n+1)/pi(n) = F(N-n)/F(n+1) needs F at n+1 and N-n."""
    F = dict(zip(flux.N_side.astype(int), flux.F))
    n_ok = [n for n in range(N) if (n + 1) in F and (N - n) in F and F[n + 1] > 0 and F[N - n] > 0]
    if len(n_ok) < 3:
        return dict(mean_abs=np.nan, std_abs=np.nan, rms=np.nan, states=0, tau_abs=np.nan, tau_eps=np.nan)
    # the longest run of consecutive states around the most visited region
    runs, cur = [], [n_ok[0]]
    for n in n_ok[1:]:
        if n == cur[-1] + 1:
            cur.append(n)
        else:
            runs.append(cur)
            cur = [n]
    runs.append(cur)
    win = max(runs, key=len)
    n = np.arange(win[0], win[-1] + 2)
    lp = np.concatenate([[0.0], np.cumsum([math.log(F[N - k]) - math.log(F[k + 1]) for k in n[:-1]])])
    p = np.exp(lp - lp.max())
    p /= p.sum()
    eps = n / N - 0.5
    a = np.abs(eps)
    mean_abs = float(p @ a)
    log_up = np.array([math.log(F[N - k]) for k in n[:-1]] + [0.0])
    tau = {obs: exact.birth_death_autocorrelation_time(lp, log_up, f) for obs, f in (("abs", a), ("eps", eps))}
    return dict(mean_abs=mean_abs, std_abs=float(np.sqrt(p @ (a - mean_abs) ** 2)),
                rms=float(np.sqrt(p @ eps**2)), states=int(n.size), tau_abs=tau["abs"], tau_eps=tau["eps"])


# -- Fig. 2: the simulated column -------------------------------------------------------

@stage("disc_profile", reads=("system", "profile", "disc_profile"))
def _disc_profile(settings, deps, ctx):
    from particles import paper_profile_case
    s = system_of(settings)
    d = {"t_warmup": 300.0, "t_average": 2000.0, "seed": 0, "dz": 0.02} | settings.get("disc_profile", {})
    N = settings.get("profile", {}).get("N", 320)
    c0 = time.process_time()
    df = paper_profile_case(N=N, W=s.W, r=s.r, e=s.e, v_b=s.v_b, t_warmup=d["t_warmup"], t_average=d["t_average"],
                            rng=d["seed"], dz=d["dz"], progress=False)
    return {"table": df[["z", "n", "T"]].copy(), "captured": df.attrs["captured"], "seed": d["seed"],
            "cpu_time": time.process_time() - c0, "pair_collisions": df.attrs["counts"]["pair"]}


@output("profiles_with_discs", needs=("profile_full", "profile_const", "disc_profile"),
        doc="n(z), T(z): disc simulation against the full theory and constant T (paper Fig. 2)")
def _write_profiles_discs(values, out, settings):
    s = system_of(settings)
    sim = values["disc_profile"]
    tab = sim["table"]
    z = tab.z.to_numpy()
    full, const = values["profile_full"]["table"], values["profile_const"]["table"]
    both = tab.rename(columns={"n": "n_sim", "T": "T_sim"})
    both["n_full"] = np.interp(z, full.z, full.n)
    both["T_full"] = np.interp(z, full.z, full["T"])
    both["n_const"] = np.interp(z, const.z, const.n)
    both.to_csv(out / "profiles_discs.csv", index=False)
    nbar = _profile_nbar(settings, s)
    z_max = float(full.z.iloc[-1])
    fig = profiles_figure(s, nbar, z_max=z_max, simulation=tab[(tab.z <= z_max) & (tab.n > 0)])
    files = ["profiles_discs.csv"] + [p.name for p in save_figure(fig, out, "fig2_profiles_discs")]
    dz = float(z[1] - z[0])
    mass = float(tab.n.sum() * dz)
    text = (f"Simulated column: {sim['pair_collisions']} pair collisions in {sim['cpu_time']:.1f} s CPU "
            f"(seed {sim['seed']}); its density integrates to {mass:.2f} = Nbar {nbar:g} x {sim['captured']:.4f} "
            f"(the fraction inside the binned height).")
    return files, text


# -- Fig. 3: eps against h ---------------------------------------------------------------

@stage("disc_sweep", reads=("system", "discs"), version=2)
def _disc_sweep(settings, deps, ctx):
    d = run_settings(settings)
    runs = _run_all(settings, ctx)
    rows = []
    for i, h in enumerate(d["hs"]):
        group = runs[i * d["n_replicas"]:(i + 1) * d["n_replicas"]]
        rows.append({"h": h, **eps_statistics(group)})
    return {"table": pd.DataFrame(rows), "runs": runs, "N": d["N"], "seed": d["seed"]}


def hydro_models(s, N, hs):
    """Hydrodynamic flux models at each h, from ONE cached flux table over (n, h): a
    profile gives the flux at every height, so each n is solved once for all h."""
    n = np.arange(1, N + 1, dtype=float)
    tab = flux_table(s, n / s.W, np.asarray(hs, dtype=float))
    return [TabulatedFlux(N, n, np.exp(tab.log_flux[:, j])) for j in range(len(hs))]


def _hopping_table(s, N, hs):
    """Exact stationary statistics of the hopping chain with hydrodynamic rates at each h."""
    rows = []
    for h, model in zip(hs, hydro_models(s, N, hs)):
        m = exact.stationary_moments(model)
        w = exact.well_moments(model, split="halves")
        rows.append(dict(h=h, mean_abs=m.mean_abs, binder=m.binder, std_within=w.std))
    return pd.DataFrame(rows)


def _crossing(h, U, target=U_STAR):
    """First h where U crosses ``target`` upwards (linear interpolation), or NaN."""
    h, U = np.asarray(h), np.asarray(U)
    k = np.nonzero((U[:-1] < target) & (U[1:] >= target))[0]
    if k.size == 0:
        return np.nan
    i = k[0]
    return float(h[i] + (target - U[i]) * (h[i + 1] - h[i]) / (U[i + 1] - U[i]))


@stage("hopping_sweep", reads=("system", "discs"), needs=("bifurcation_full",))
def _hopping_sweep(settings, deps, ctx):
    d = run_settings(settings)
    s = run_system(settings)
    hc = deps["bifurcation_full"]["h_c"]
    hs = np.unique(np.concatenate([np.linspace(0.5 * hc, 2.0 * hc, 61), d["hs"]]))
    table = _hopping_table(s, d["N"], hs)
    return {"table": table, "h_c": _crossing(table.h, table.binder)}


@output("fig3", needs=("bifurcation_full", "bifurcation_simplified", "hopping_sweep", "disc_sweep"),
        doc="eps against h: full and simplified theory, hopping model (hydrodynamic rates, exact) and discs (paper Fig. 3)")
def _write_fig3(values, out, settings):
    s = system_of(settings)
    full, simp = values["bifurcation_full"], values["bifurcation_simplified"]
    hop, disc = values["hopping_sweep"], values["disc_sweep"]
    hop["table"].to_csv(out / "fig3_hopping.csv", index=False)
    dt = disc["table"]
    dt.to_csv(out / "fig3_discs.csv", index=False)
    h_disc = _crossing(dt.h, dt.binder) if len(dt) > 1 else np.nan
    crit = pd.DataFrame({"source": ["full theory", "simplified theory", "hopping model (exact, Binder)",
                                    "disc simulation (Binder)"],
                         "h_c": [full["h_c"], simp["h_c"], hop["h_c"], h_disc]})
    crit.to_csv(out / "fig3_critical.csv", index=False)
    fig = Figure(figsize=(5.8, 4.2), layout="constrained")
    ax = fig.subplots()
    for df, color, name in ((full["table"], "C0", "full theory"), (simp["table"], "C2", "simplified theory")):
        st = df[(df.eps >= 0) & df.stable].sort_values("h")
        ax.plot(st.h, st.eps, "-", color=color, label=f"{name} (stable eps >= 0)")
    ht = hop["table"]
    ax.plot(ht.h, ht.mean_abs, "--", color="C1", label=f"hopping model, exact <|eps|> (N = {disc['N']})")
    ax.errorbar(dt.h, dt.mean_abs, yerr=2 * dt.mean_abs_se, fmt="o", color="k", ms=4, capsize=2,
                label="discs, time-averaged |eps| (2 SE)")
    for h_c, color in ((full["h_c"], "C0"), (simp["h_c"], "C2"), (hop["h_c"], "C1"), (h_disc, "k")):
        if np.isfinite(h_c):
            ax.axvline(h_c, color=color, lw=0.6, alpha=0.6)
    ax.set_xlabel("h")
    ax.set_ylabel("|eps|")
    ax.set_xlim(min(ht.h.min(), dt.h.min()), max(ht.h.max(), dt.h.max()))
    ax.legend(fontsize=7, loc="upper left")
    files = ["fig3_hopping.csv", "fig3_discs.csv", "fig3_critical.csv"] + \
        [p.name for p in save_figure(fig, out, "fig3_eps_vs_h")]
    text = ("Critical heights: " + "; ".join(f"{r.source}: {r.h_c:.4f}" for r in crit.itertuples()) +
            f". Disc runs: {int(dt.pair_collisions.sum())} pair collisions in {dt.cpu_time.sum():.1f} s CPU "
            f"(seed {disc['seed']}). The finite-N heights use the Binder cumulant crossing U* = {U_STAR:.4f}.")
    return files, text


# -- Fig. 4: eps(t) ---------------------------------------------------------------------

@stage("fig4_runs", reads=("system", "discs", "fig4"))
def _fig4_runs(settings, deps, ctx):
    d = run_settings(settings)
    f = {"t_end": 2000.0, "dt_sample": 1.0, "dt": 0.05, "seed": 11} | settings.get("fig4", {})
    s = run_system(settings)
    h, N = d["hs"][0], d["N"]
    disc = _run_all(dict(settings, discs=dict(settings.get("discs", {}), hs=[h], n_replicas=1,
                                             t_warmup=0.0, t_run=f["t_end"], sample_dt=f["dt_sample"])), ctx)[0]
    model = HydroFlux(s, N, h)
    ss = np.random.SeedSequence(f["seed"]).spawn(2)
    hop = gillespie.simulate(model, f["t_end"], f["dt_sample"], n0=N // 2, rng=ss[0])
    sde = langevin.simulate(model, f["t_end"], f["dt"], f["dt_sample"], method="weak2", eps0=0.0, rng=ss[1])
    return {"disc": disc, "hop_t": hop.t, "hop_eps": hop.eps[0], "sde_t": sde.t, "sde_eps": sde.eps[0],
            "exact_std": exact.well_moments(model, split="halves").std,
            "lna_std": math.sqrt(exact.linear_noise_variance(model)) if any(
                p.stable and p.eps > 0 for p in exact.fixed_points(model)) else np.nan,
            "mu": s.mu(h, N / s.W), "N": N, "h": h, "W": s.W, "seed": f["seed"]}


def _late_std(t, eps):
    late = eps[t >= 0.5 * t[-1]]
    a = np.abs(late)
    return float(a.std()) if a.mean() > 3 * a.std() else float(late.std())


@output("fig4", needs=("fig4_runs", "bifurcation_full"),
        doc="eps(t) of the discs beside hopping-model and Langevin trajectories (paper Fig. 4)")
def _write_fig4(values, out, settings):
    v = values["fig4_runs"]
    disc = v["disc"]
    rows = [("discs", disc["t"], disc["eps"]), ("hopping model", v["hop_t"], v["hop_eps"]),
            ("Langevin (weak2)", v["sde_t"], v["sde_eps"])]
    tidy = pd.concat([pd.DataFrame({"source": name, "t": t, "eps": e}) for name, t, e in rows], ignore_index=True)
    tidy.to_csv(out / "fig4_eps.csv", index=False)
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (name, t, e) in zip(axes, rows):
        ax.plot(t, e, lw=0.6)
        ax.set_ylabel("eps")
        ax.set_ylim(-0.5, 0.5)
        ax.set_title(name, fontsize=9)
    axes[-1].set_xlabel("t")
    files = ["fig4_eps.csv"] + [p.name for p in save_figure(fig, out, "fig4_eps_t")]
    mu_c = values["bifurcation_full"]["h_c"] * v["mu"] / v["h"]
    stds = {name: _late_std(t, e) for name, t, e in rows}
    paper = (4 * v["N"] * (v["mu"] - 4)) ** -0.5 if v["mu"] > 4 else np.nan
    shifted = (4 * v["N"] * (v["mu"] - mu_c)) ** -0.5 if v["mu"] > mu_c else np.nan
    text = (f"N = {v['N']} discs at h = {v['h']} in compartments of width W = {v['W']}: the paper lowers N "
            f"for this figure; keeping Nbar = N/W = {v['N'] / v['W']:g} keeps mu = {v['mu']:.3f} and the "
            f"flux per disc of Fig. 3 while the fluctuations grow as N^(-1/2). Within-state std of eps over the "
            f"second half: " + ", ".join(f"{k} {x:.4f}" for k, x in stds.items()) +
            f"; exact chain {v['exact_std']:.4f}, linear noise {v['lna_std']:.4f}, paper's formula "
            f"[4N(mu-4)]^(-1/2) = {paper:.4f}, the same with the full theory's mu_c = {mu_c:.3f} in place of 4: "
            f"{shifted:.4f}.")
    return files, text


# -- the three-way cross-check ----------------------------------------------------------

@output("crosscheck", needs=("disc_sweep",),
        doc="discs against the hopping model (hydrodynamic and measured flux) and the Langevin equation")
def _write_crosscheck(values, out, settings):
    disc = values["disc_sweep"]
    d = run_settings(settings)
    s = run_system(settings)
    N = d["N"]
    rows = []
    order = np.argsort(d["hs"])  # the flux table wants increasing heights
    models = dict(zip(np.asarray(d["hs"])[order], hydro_models(s, N, np.asarray(d["hs"])[order])))
    for i, h in enumerate(d["hs"]):
        group = disc["runs"][i * d["n_replicas"]:(i + 1) * d["n_replicas"]]
        st = disc["table"].iloc[i]
        hydro = models[h]
        ex = exact.stationary_moments(hydro)
        w = exact.well_moments(hydro, split="halves")
        folded = bool(st.folded)
        hop_std = w.std if folded else math.sqrt(ex.second)
        from reduced.estimators import exact_value
        fp_mean = exact_value(hydro, "mean_abs", of="diffusion")
        fp_std = exact_value(hydro, "well_std", of="diffusion") if folded else \
            math.sqrt(exact_value(hydro, "second_moment", of="diffusion"))
        meas = window_chain_statistics(measured_flux(group), N)
        meas_std = meas["std_abs"] if folded else meas["rms"]  # the discs' definition (eps_statistics)
        meas_tau = meas["tau_abs"] if folded else meas["tau_eps"]
        hyd_tau = exact.integrated_autocorrelation_time(hydro, "abs_eps" if folded else "eps")
        for name, m_abs, sd, tau in (("hopping, hydrodynamic flux (exact)", ex.mean_abs, hop_std, hyd_tau),
                                     ("hopping, measured flux (exact, window)", meas["mean_abs"], meas_std, meas_tau),
                                     ("Langevin, hydrodynamic flux (Fokker-Planck)", fp_mean, fp_std, np.nan)):
            rows.append(dict(h=h, model=name, disc_tau_int=st.tau_int, model_tau_int=tau,
                             tau_ratio=st.tau_int / tau, tau_ratio_rel_se=st.tau_int_rel_se,
                             disc_mean_abs=st.mean_abs, disc_mean_abs_se=st.mean_abs_se,
                             model_mean_abs=m_abs, diff_mean_abs=st.mean_abs - m_abs,
                             z_mean_abs=(st.mean_abs - m_abs) / st.mean_abs_se,
                             disc_std=st.std_within, disc_std_se=st.std_within_se, model_std=sd,
                             diff_std=st.std_within - sd, z_std=(st.std_within - sd) / st.std_within_se))
    df = pd.DataFrame(rows)
    df.to_csv(out / "crosscheck.csv", index=False)
    parts = []
    for m, g in df.groupby("model", sort=False):
        ok = int(np.sum((np.abs(g.z_mean_abs) < 3) & (np.abs(g.z_std) < 3)))
        parts.append(f"{m}: within 3 SE in both <|eps|> and the std at {ok} of {len(g)} heights "
                     f"(max |z| {g.z_mean_abs.abs().max():.1f} and {g.z_std.abs().max():.1f})")
    meas = df[df.model.str.startswith("hopping, measured")]
    text = ("Differences disc - model in units of the disc estimate's standard error (batch means), "
            "one row per height and model in crosscheck.csv. " + "; ".join(parts) + ". The hydrodynamic "
            "flux carries the error of the column theory, the Langevin equation adds the diffusion "
            "approximation. For the chain fed by the flux measured in the same runs, agreement in the static "
            "moments is nearly an identity (the occupation times of any birth-death path satisfy detailed "
            "balance with its own jump rates), so the test of the Markov assumption (uncorrelated slit "
            "passages) is dynamic: the integrated autocorrelation time of eps in the runs over the chain's "
            "exact one is " + ", ".join(f"{r.tau_ratio:.2f} +- {r.tau_ratio * r.tau_ratio_rel_se:.2f} "
                                          f"(h = {r.h:g})" for r in meas.itertuples()) + ".")
    fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    a, b = fig.subplots(1, 2)
    first = df.drop_duplicates("h")
    a.errorbar(first.h, first.disc_mean_abs, yerr=2 * first.disc_mean_abs_se, fmt="ko", ms=4, capsize=2,
               label="discs (2 SE)")
    for k, (m, g) in enumerate(df.groupby("model", sort=False)):
        a.plot(g.h, g.model_mean_abs, "s--"[k % 2] if k < 2 else "^:", color=f"C{k}", ms=4, label=m)
        if np.isfinite(g.tau_ratio).any():
            b.errorbar(g.h, g.tau_ratio, yerr=g.tau_ratio * g.tau_ratio_rel_se, fmt="o", color=f"C{k}",
                       capsize=2, label=m)
    b.axhline(1.0, color="k", lw=0.6)
    a.set_xlabel("h")
    a.set_ylabel("<|eps|>")
    a.legend(fontsize=6)
    b.set_xlabel("h")
    b.set_ylabel("tau_int(discs) / tau_int(chain)")
    b.legend(fontsize=6)
    return ["crosscheck.csv"] + [p.name for p in save_figure(fig, out, "crosscheck")], text
