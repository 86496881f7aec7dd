"""Stage of the hopping model: a Gillespie simulation of the chain (``reduced.chain.gillespie``)
against its exact stationary law (``reduced.chain.exact``)."""

import dataclasses

import numpy as np

from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core import validation
from reduced.theory.flux import HydroFlux
from reduced.theory.models import SimplifiedFlux

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from .theory import system_of

register_section("hopping", {
    "N": Field("int", 40, "discs in the box", lo=2),
    "model": Field("str", "simplified", "flux model: the simplified theory in reduced units (mu) or the "
                   "hydrodynamic flux of the system (h, W)", choices=("simplified", "hydro")),
    "mu": Field("float", 5.0, "simplified model: mu of paper eq. (mu)", lo=0.0),
    "h": Field("float", 0.9, "hydro model: slit height", lo=0.0),
    "W": Field("float", None, "hydro model: compartment width of this run; unset: the system's W", lo=0.0, lo_open=True),
    "t_end": positive_float(2000.0, "duration of each replica (1/F0 for the simplified model, else physical time)"),
    "dt_sample": positive_float(1.0, "sampling interval"),
    "n_replicas": Field("int", 4, "independent replicas", lo=1, hi=10_000),
    "seed": seed_field(2024),
}, "a Gillespie run of the two-compartment chain")


def flux_model(settings):
    """The scene's flux model: ``SimplifiedFlux(N, mu)`` in reduced time units, or the
    hydrodynamic ``HydroFlux(system, N, h)`` in physical ones."""
    hp = settings["hopping"]
    if hp["model"] == "hydro":
        s = system_of(settings)
        if hp["W"] is not None:  # this run's compartment width (e.g. Fig. 4: fewer discs, same Nbar)
            s = dataclasses.replace(s, W=hp["W"])
        return HydroFlux(s, hp["N"], hp["h"])
    return SimplifiedFlux(hp["N"], hp["mu"])


def _replica_task(args):
    model, t_end, dt_sample, seed = args
    r = gillespie.simulate(model, t_end, dt_sample, n_replicas=1, rng=seed)
    return r.eps[0], r.events[0], r.cpu_time


def folded_histogram(eps, N, pi):
    """Empirical and exact laws of |eps| on n >= N/2 (pi is symmetric, so runs that stay in
    one state compare too), after the first tenth of each replica."""
    S = eps.shape[1]
    n = np.rint((eps[:, S // 10:] + 0.5) * N).astype(int).ravel()
    k = np.arange(N + 1)
    fold = np.maximum(k, N - k)
    emp = np.bincount(fold[n], minlength=N + 1) / n.size
    ex = np.bincount(fold, weights=pi, minlength=N + 1)
    keep = k >= N - N // 2
    return {"n": k[keep], "abs_eps": k[keep] / N - 0.5, "empirical": emp[keep], "exact": ex[keep]}


@stage("hopping", reads=("system", "hopping"))
def _hopping(settings, deps, ctx):
    hp = settings["hopping"]
    samples = int(hp["t_end"] / hp["dt_sample"]) + 1
    validation.check_memory(8.0 * hp["n_replicas"] * samples * 2 + 64.0 * (hp["N"] + 1),
                            "hopping.N, hopping.n_replicas, hopping.t_end / hopping.dt_sample")
    model = flux_model(settings)
    seeds = replica_seeds(hp["seed"], hp["n_replicas"])
    res = ctx.map(_replica_task, [(model, hp["t_end"], hp["dt_sample"], s) for s in seeds])
    eps = np.array([r[0] for r in res])
    t = np.arange(eps.shape[1]) * hp["dt_sample"]
    pi = exact.stationary_distribution(model)
    return {"t": t, "eps": eps, "events": np.array([r[1] for r in res]), "cpu_time": float(sum(r[2] for r in res)),
            "N": model.N, "seed": hp["seed"], "histogram": folded_histogram(eps, model.N, pi),
            "eps_star": stable_asymmetry(model), "time_units": "1/F0" if hp["model"] == "simplified" else "sim",
            "mean_abs": float(np.abs(eps[:, eps.shape[1] // 10:]).mean()),
            "exact_mean_abs": exact.stationary_moments(model).mean_abs}
