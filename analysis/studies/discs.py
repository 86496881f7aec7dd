"""The disc simulation runs that scenes share: the ``[discs]`` section and the sweep over
slit heights (one task per height and replica, each with its own seed, a child of the
section's SeedSequence; ``analysis.tasks.disc_run``)."""

import dataclasses

import pandas as pd

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from ..tasks import disc_run
from .disc_statistics import binder_crossing, eps_statistics
from .theory import system_of

register_section("discs", {
    "N": Field("int", 360, "discs in the box", lo=2),
    "W": Field("float", None, "compartment width of the disc runs; unset: the system's W", lo=0.0, lo_open=True),
    "h": positive_float(0.9, "slit height of a single run (and of a sweep without hs)"),
    "hs": Field("list", None, "slit heights of a sweep; unset: [h]", item=positive_float(None)),
    "t_warmup": Field("float", 500.0, "simulated time discarded before measuring", lo=0.0),
    "t_run": positive_float(5000.0, "simulated time measured after the warm-up"),
    "n_replicas": Field("int", 2, "independent runs per height", lo=1, hi=1000),
    "seed": seed_field(7),
    "sample_dt": positive_float(1.0, "interval at which eps is recorded"),
    "tc": Field("float", 1e-5, "TC model: a collision is elastic if a partner collided less than tc ago", lo=0.0),
    "v_elastic": Field("float", None, "collisions slower than this are elastic; unset: 1e-4 v_b", lo=0.0),
}, "event-driven runs of the two-compartment disc gas")


def disc_settings(settings):
    """The ``[discs]`` section with ``hs`` filled in."""
    d = dict(settings["discs"])
    d["hs"] = list(d["hs"]) if d["hs"] is not None else [d["h"]]
    return d


def run_system(settings):
    """The system of the disc runs: the scene's, with ``discs.W`` if given."""
    s = system_of(settings)
    W = settings["discs"]["W"]
    return s if W is None else dataclasses.replace(s, W=W)


def run_discs(settings, ctx, **override):
    """All runs of the ``[discs]`` section (with ``override`` applied to it), in the order
    height by height, replica by replica."""
    d = disc_settings(settings) | override
    s = run_system(settings)
    seeds = replica_seeds(d["seed"], len(d["hs"]) * d["n_replicas"])
    args = [(s.params(), d["N"], h, d["t_warmup"], d["t_run"], d["sample_dt"], d["tc"], d["v_elastic"],
             seeds[i * d["n_replicas"] + k], ctx.cache)
            for i, h in enumerate(d["hs"]) for k in range(d["n_replicas"])]
    return ctx.map(disc_run, args)


def by_height(runs, hs, n_replicas):
    """The runs of each height, in the order of ``hs``."""
    return [runs[i * n_replicas:(i + 1) * n_replicas] for i in range(len(hs))]


@stage("disc_sweep", reads=("system", "discs"))
def _disc_sweep(settings, deps, ctx):
    d = disc_settings(settings)
    runs = run_discs(settings, ctx)
    rows = [{"h": h, **eps_statistics(group)} for h, group in zip(d["hs"], by_height(runs, d["hs"], d["n_replicas"]))]
    table = pd.DataFrame(rows)
    return {"table": table, "runs": runs, "h_c": binder_crossing(table.h, table.binder) if len(table) > 1 else float("nan"), "N": d["N"], "seed": d["seed"], "hs": d["hs"],
            "n_replicas": d["n_replicas"], "W": run_system(settings).W}
