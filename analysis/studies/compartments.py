"""The ``compartments`` scene: K compartments in a row (van der Meer, van der Weele and
Lohse, PRE 63, 061304 (2001)).

- The mean-field bifurcation diagram against mu for K = 2..5 (simplified flux in reduced
  units, ``reduced.compartments.bifurcation_mu``): the uniform state stable up to
  mu = K^2, the one-peaked states born at the saddle-node ``saddle_node_mu(K)``.
- The exact stationary law of the cluster fraction max_k N_k / N of the hopping chain
  (product form, ``cluster_fraction_distribution``) at a few mu across the hysteresis
  window, where the law is bimodal: both the uniform and the clustered state carry weight.
- The chain simulated (``reduced.compartments`` SSA) against that law, and a slow ramp of
  mu up and down through the window, which shows the hysteresis (when the simulators are
  available; see the stages).
- The discs: K = 3 disc runs (``particles.Simulation(K=3)``) at a few slit heights, their
  cluster-fraction histogram beside the exact chain's with the paper's hydrodynamic rates,
  and a ramp of h up and down.
"""

import numpy as np
import pandas as pd

from reduced.compartments import (
    bifurcation_mu,
    cluster_fraction_distribution,
    cluster_law,
    compartments,
    ramp,
    saddle_node_mu,
    stationary_states,
)
from reduced.core.estimators import batch_means
from reduced.theory.flux import HydroFlux
from reduced.theory.models import SimplifiedFlux

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from ..tasks import compartment_run
from .theory import system_of


def _mu_rule(v):
    if not v["mu_max"] > v["mu_min"]:
        return f"mu_max must exceed mu_min, got mu_min = {v['mu_min']!r}, mu_max = {v['mu_max']!r}"
    return None


register_section("compartments", {
    "K": Field("list", [2, 3, 4, 5], "numbers of compartments of the bifurcation diagram",
               item=Field("int", lo=2, hi=12), min_items=1),
    "mu_min": Field("float", 2.0, "smallest mu of the diagram", lo=0.0, lo_open=True),
    "mu_max": Field("float", 30.0, "largest mu of the diagram", lo=0.0, lo_open=True),
    "n_mu": Field("int", 300, "mu values of the diagram", lo=2, hi=100_000),
    "law_K": Field("int", 3, "compartments of the stationary law", lo=2, hi=12),
    "law_N": Field("int", 300, "discs of the stationary law", lo=2, hi=100_000),
    "law_mu": Field("list", [6.0, 7.0, 8.0, 9.0, 10.0], "mu of the stationary law (reduced units)",
                    item=Field("float", lo=0.0, lo_open=True), min_items=1),
    "disc_K": Field("int", 3, "compartments of the disc runs (a row, each of the system's width W)", lo=2, hi=12),
    "disc_N": Field("int", 540, "discs of the disc runs (540 in three compartments of width 1.6: the load of the "
                                "paper's Fig. 3 per compartment)", lo=2),
    "disc_h": Field("list", [0.3, 0.5, 0.7, 0.9], "slit heights of the disc runs (an even start at each)",
                    item=positive_float(None)),
    "disc_t_warmup": Field("float", 500.0, "simulated time discarded before measuring", lo=0.0),
    "disc_t_run": positive_float(5000.0, "simulated time measured at each height"),
    "disc_replicas": Field("int", 2, "independent runs per height and of the ramp", lo=1, hi=1000),
    "disc_sample_dt": positive_float(1.0, "interval at which the occupations are recorded"),
    "ramp_h": Field("list", [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
                    "slit heights of the ramp, visited up and then down again", item=positive_float(None),
                    min_items=2),
    "ramp_t_step": positive_float(500.0, "simulated time at each height of the ramp (the second half measured)"),
    "chain_replicas": Field("int", 16, "replicas of the chain's ramp", lo=1, hi=100_000),
    "seed": seed_field(31),
}, "K compartments in a row: bifurcation diagram, exact stationary law, chain and discs", rules=(_mu_rule,))

_DISC_READS = ("compartments.disc_K", "compartments.disc_N", "compartments.disc_sample_dt", "compartments.seed",
               "discs.tc", "discs.v_elastic", "system")


@stage("compartments_bifurcation", reads=("compartments.K", "compartments.mu_min", "compartments.mu_max",
                                          "compartments.n_mu"))
def _compartments_bifurcation(settings, deps, ctx):
    """Every stationary state and saddle-node for each K, one table each."""
    v = settings["compartments"]
    mus = np.linspace(v["mu_min"], v["mu_max"], v["n_mu"])
    states, saddles, rows = [], [], []
    for K in v["K"]:
        b = bifurcation_mu(K, mus)
        states.append(b.states[["mu", "peaks", "type", "arrangement", "x_hi", "x_lo", "stable",
                                "unstable_directions"]].assign(K=K))
        saddles.append(b.saddle_nodes.assign(K=K))
        rows.append(dict(K=K, uniform_instability=b.uniform_instability, K_squared=K * K,
                         saddle_node_mu=saddle_node_mu(K) if K > 2 else 4.0, seconds=b.seconds))
    return {"states": pd.concat(states, ignore_index=True), "saddle_nodes": pd.concat(saddles, ignore_index=True),
            "summary": pd.DataFrame(rows)}


@stage("compartments_law", reads=("compartments.law_K", "compartments.law_N", "compartments.law_mu"))
def _compartments_law(settings, deps, ctx):
    """The exact law of max_k N_k / N at each mu (row, simplified flux)."""
    v = settings["compartments"]
    K, N = v["law_K"], v["law_N"]
    parts = []
    for mu in v["law_mu"]:
        x, p = cluster_fraction_distribution(SimplifiedFlux(N, mu), K)
        parts.append(pd.DataFrame({"mu": mu, "K": K, "N": N, "fraction": x, "probability": p}))
    return pd.concat(parts, ignore_index=True)


def _cluster_fraction(run):
    return run["n_k"].max(axis=1) / run["N"]


@stage("compartments_discs", reads=_DISC_READS + ("compartments.disc_h", "compartments.disc_t_warmup",
                                                  "compartments.disc_t_run", "compartments.disc_replicas"))
def _compartments_discs(settings, deps, ctx):
    """K-compartment disc runs from an even start at each height: the mean cluster
    fraction max_k N_k / N (batch means over the pooled replicas) and its histogram,
    beside the exact chain with the paper's hydrodynamic rates (its law and its
    mean-field stable states)."""
    v, d = settings["compartments"], settings["discs"]
    s = system_of(settings)
    K, N, reps = v["disc_K"], v["disc_N"], v["disc_replicas"]
    seeds = replica_seeds([v["seed"], 1], len(v["disc_h"]) * reps)
    t_total = v["disc_t_warmup"] + v["disc_t_run"]
    args = [(s.params(), N, K, [(h, t_total)], None, None, v["disc_sample_dt"], d["tc"], d["v_elastic"],
             seeds[i * reps + k], ctx.cache) for i, h in enumerate(v["disc_h"]) for k in range(reps)]
    runs = ctx.map(compartment_run, args)
    rows, hists = [], []
    edges = np.linspace(1.0 / K, 1.0, 41)
    for i, h in enumerate(v["disc_h"]):
        mine = runs[i * reps:(i + 1) * reps]
        keep = [r["t"] >= v["disc_t_warmup"] for r in mine]
        x = np.array([_cluster_fraction(r)[m] for r, m in zip(mine, keep)])
        # a cluster fraction is positive, so the mean_abs estimator is its mean
        mean, se = batch_means(x, "mean_abs", n_batches=min(20, x.shape[1] // 2))
        theory = compartments(K, HydroFlux(s, N, h))
        law, states = cluster_law(theory), stationary_states(theory)
        stable = states[states.stable]
        rows.append(dict(h=h, disc_mean=mean, disc_se=se, chain_mean=float(np.sum(law.fractions * law.p)),
                         stable_states=", ".join(sorted({f"{t} {xh:.3f}" for t, xh in zip(stable.type, stable.x_hi)})),
                         pair_collisions=sum(r["counts"]["pair"] for r in mine),
                         cpu_time=sum(r["cpu_time"] for r in mine)))
        hist, _ = np.histogram(x.ravel(), bins=edges, density=True)
        hists.append(pd.DataFrame({"h": h, "lo": edges[:-1], "hi": edges[1:], "disc_density": hist}))
        hists.append(pd.DataFrame({"h": h, "fraction": law.fractions, "chain_p": law.p}))
    return {"table": pd.DataFrame(rows), "histograms": pd.concat(hists, ignore_index=True)}


@stage("compartments_ramp_discs", reads=_DISC_READS + ("compartments.ramp_h", "compartments.ramp_t_step",
                                                       "compartments.disc_replicas"))
def _compartments_ramp_discs(settings, deps, ctx):
    """A slow ramp of h up and down again, from an even start: the mean cluster
    fraction over the second half of each step, per direction (hysteresis)."""
    v, d = settings["compartments"], settings["discs"]
    s = system_of(settings)
    K, N, reps, dt = v["disc_K"], v["disc_N"], v["disc_replicas"], v["ramp_t_step"]
    up, path = _ramp_path(v)
    seeds = replica_seeds([v["seed"], 2], reps)
    args = [(s.params(), N, K, [(h, dt) for h in path], None, None, v["disc_sample_dt"], d["tc"], d["v_elastic"],
             seeds[k], ctx.cache) for k in range(reps)]
    runs = ctx.map(compartment_run, args)
    rows = []
    for k, r in enumerate(runs):
        x = _cluster_fraction(r)
        for i, h in enumerate(path):
            m = (r["t"] >= (i + 0.5) * dt) & (r["t"] < (i + 1) * dt)
            rows.append(dict(replica=k, step=i, h=h, direction="up" if i < len(up) else "down",
                             cluster_fraction=float(x[m].mean()) if m.any() else np.nan))
    return pd.DataFrame(rows)


def _ramp_path(v):
    up = list(v["ramp_h"])
    return up, up + up[-2::-1]


@stage("compartments_ramp_chain", reads=("system", "compartments.disc_K", "compartments.disc_N",
                                         "compartments.disc_sample_dt", "compartments.ramp_h",
                                         "compartments.ramp_t_step", "compartments.chain_replicas",
                                         "compartments.seed"))
def _compartments_ramp_chain(settings, deps, ctx):
    """The disc ramp for the hopping chain with the paper's hydrodynamic rates (the same
    heights, durations and even start; time in the disc simulation's units): the mean
    cluster fraction over the second half of each step, per replica."""
    v = settings["compartments"]
    s = system_of(settings)
    K, N, dt = v["disc_K"], v["disc_N"], v["ramp_t_step"]
    up, path = _ramp_path(v)
    models = {h: compartments(K, HydroFlux(s, N, h)) for h in up}
    r = ramp([(models[h], dt) for h in path], v["disc_sample_dt"], n_replicas=v["chain_replicas"],
                   rng=np.random.SeedSequence([v["seed"], 3]), progress=False)
    x = r.counts.max(axis=2) / N
    rows = []
    for i, h in enumerate(path):
        m = (r.t >= (i + 0.5) * dt) & (r.t < (i + 1) * dt)
        for k in range(x.shape[0]):
            rows.append(dict(replica=k, step=i, h=h, direction="up" if i < len(up) else "down",
                             cluster_fraction=float(x[k, m].mean())))
    return pd.DataFrame(rows)
