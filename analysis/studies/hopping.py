"""Stages and outputs of the hopping model (Gillespie simulation of the chain) against
its exact stationary law."""

import dataclasses

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from reduced import exact, gillespie
from reduced.flux import HydroFlux
from reduced.models import SimplifiedFlux

from ..executors import replica_seeds
from ..report import save_figure
from ..scene import POS, SEED, Field, register_section
from ..stages import output, stage
from .theory import system_of

DEFAULTS = dict(N=40, h=0.9, model="simplified", mu=5.0, t_end=2000.0, dt_sample=1.0, n_replicas=4, seed=2024)
register_section("hopping", {
    "N": Field("int", lo=2), "h": Field("float", lo=0.0), "W": Field("float", **POS),
    "model": Field("str", choices=("simplified", "hydro")), "mu": Field("float", lo=0.0),
    "t_end": Field("float", **POS), "dt_sample": Field("float", **POS), "n_replicas": Field("int", lo=1),
    "seed": SEED})


def hopping_settings(settings):
    return DEFAULTS | settings.get("hopping", {})


def flux_model(settings):
    """The scene's flux model: ``SimplifiedFlux(N, mu)`` in reduced time units, or the
    hydrodynamic ``HydroFlux(system, N, h)`` in physical ones."""
    hp = hopping_settings(settings)
    if hp["model"] == "hydro":
        s = system_of(settings)
        if "W" in hp:  # this run's compartment width (e.g. Fig. 4: fewer discs, same Nbar)
            s = dataclasses.replace(s, W=hp["W"])
        return HydroFlux(s, hp["N"], hp["h"])
    return SimplifiedFlux(hp["N"], hp["mu"])


def _replica_task(args):
    model, t_end, dt_sample, seed = args
    r = gillespie.simulate(model, t_end, dt_sample, n_replicas=1, rng=seed)
    return r.eps[0], r.events[0], r.cpu_time


@stage("hopping", reads=("system", "hopping"))
def _hopping(settings, deps, ctx):
    hp = hopping_settings(settings)
    model = flux_model(settings)
    seeds = replica_seeds(hp["seed"], hp["n_replicas"])
    res = ctx.map(_replica_task, [(model, hp["t_end"], hp["dt_sample"], s) for s in seeds])
    eps = np.array([r[0] for r in res])
    t = np.arange(eps.shape[1]) * hp["dt_sample"]
    pi = exact.stationary_distribution(model)
    return {"t": t, "eps": eps, "events": np.array([r[1] for r in res]), "cpu_time": float(sum(r[2] for r in res)),
            "pi": pi, "N": model.N, "seed": hp["seed"],
            "exact_mean_abs": exact.stationary_moments(model).mean_abs}


@output("hopping", needs=("hopping",), doc="a short Gillespie run of the hopping model against its exact stationary law")
def _write_hopping(values, out, settings):
    v = values["hopping"]
    eps, t, N = v["eps"], v["t"], v["N"]
    R, S = eps.shape
    tidy = pd.DataFrame({"replica": np.repeat(np.arange(R), S), "t": np.tile(t, R), "eps": eps.ravel()})
    tidy.to_csv(out / "hopping_eps.csv", index=False)
    # folded onto |eps| (pi is symmetric), so that runs that stay in one state compare too
    n = np.rint((eps[:, S // 10:] + 0.5) * N).astype(int).ravel()
    k = np.arange(N + 1)
    fold = np.maximum(k, N - k)
    emp = np.bincount(fold[n], minlength=N + 1) / n.size
    ex = np.bincount(fold, weights=v["pi"], minlength=N + 1)
    keep = k >= N - N // 2
    hist = pd.DataFrame({"n": k[keep], "abs_eps": k[keep] / N - 0.5, "empirical": emp[keep], "exact": ex[keep]})
    hist.to_csv(out / "hopping_histogram.csv", index=False)
    fig = Figure(figsize=(8.0, 3.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    for r in range(min(R, 3)):
        a.plot(t, eps[r], lw=0.6)
    a.set_xlabel("t")
    a.set_ylabel("eps")
    b.bar(hist.abs_eps, hist.empirical, width=1.0 / N, alpha=0.5, label="Gillespie")
    b.plot(hist.abs_eps, hist.exact, "k.-", lw=0.8, label="exact stationary law")
    b.set_xlabel("|eps|")
    b.legend(fontsize=8)
    files = ["hopping_eps.csv", "hopping_histogram.csv"] + [p.name for p in save_figure(fig, out, "hopping")]
    mean_abs = float(np.abs(eps[:, S // 10:]).mean())
    text = (f"{R} replicas of N = {N} discs, {int(v['events'].sum())} events in {v['cpu_time']:.2f} s CPU "
            f"(seed {v['seed']}). Time-averaged <|eps|> = {mean_abs:.4f} against the exact "
            f"{v['exact_mean_abs']:.4f}.")
    return files, text
