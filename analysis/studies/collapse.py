"""The ``collapse`` scene: the life time of a cluster started in one compartment just past
its saddle-node (van der Meer, van der Weele, Reimann and Lohse, "Sudden collapse of a
granular cluster", PRL 88, 174302 (2002)).

Past the saddle-node mu_sn the clustered state no longer exists, but a cluster started
in compartment 0 lingers near its ghost for a time that diverges like
(mu_sn - mu)^(-1/2), then collapses abruptly (``reduced.compartments.collapse``):

- mean field: the flow integrated from the cluster, against the normal form's
  ``pi / sqrt(a b (mu_sn - mu))``;
- the hopping chain: the exact mean first-passage time from (N, 0, ..., 0) to the
  collapse (x_0 below the threshold) on the composition lattice
  (``reduced.compartments.mfpt``) for several N. Noise lets the cluster leave the ghost
  early, so the life time saturates near the fold, at a value that grows like N^(1/3)
  (the noisy saddle-node: y' = a d + b y^2 + noise of strength ~1/N has the time scale
  N^(1/3) at d = 0); the scene fits T = A N^p + C at the fold through the three largest N.

Times are in units of tau = N F0 t (reduced units), where the mean-field life time does
not depend on N.
"""

import math

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from reduced.compartments import bottleneck, cluster_lifetime, compartments, mfpt, reduced_lifetime
from reduced.theory.flux import HydroFlux
from reduced.theory.models import SimplifiedFlux

from ..executors import replica_seeds
from ..scene import Field, positive_float, register_section, seed_field
from ..stages import stage
from ..tasks import compartment_run
from .theory import system_of

register_section("collapse", {
    "K": Field("int", 3, "compartments in the row", lo=3, hi=12),
    "distances": Field("list", [0.3, 0.1, 0.03, 0.01, 0.003, 0.001, 3e-4, 1e-4],
                       "relative distances (mu_sn - mu) / mu_sn past the saddle-node",
                       item=Field("float", lo=0.0, lo_open=True, hi=1.0, hi_open=True), min_items=2),
    "threshold": Field("float", None, "cluster fraction x_0 that counts as collapsed; default: the midpoint of "
                                      "the saddle-node's x_hi and 1/K", lo=0.0, lo_open=True, hi=1.0, hi_open=True),
    "chain_N": Field("list", [50, 100, 200, 400, 800], "N of the exact chain's life times (the composition lattice)",
                     item=Field("int", lo=3, hi=2000)),
    "disc_N": Field("int", 540, "discs of the disc runs, all in compartment 0 at the start", lo=2),
    "disc_h": Field("list", [0.3, 0.4, 0.5, 0.6, 0.7, 0.8], "slit heights of the disc runs (the paper's theory "
                    "puts the saddle-node of N = 540 in three compartments of width 1.6 at h = 0.42)",
                    item=positive_float(None)),
    "disc_replicas": Field("int", 4, "independent runs per height", lo=1, hi=1000),
    "disc_t_max": positive_float(10000.0, "longest simulated time of a disc run (a longer life is censored)"),
    "disc_sample_dt": positive_float(1.0, "interval at which the occupations are recorded"),
    "seed": seed_field(41),
}, "the life time of a cluster past its saddle-node: mean field, bottleneck law, exact chain, discs")


def _threshold(v, b):
    return 0.5 * (b.x[0] + 1.0 / v["K"]) if v["threshold"] is None else v["threshold"]


@stage("collapse_meanfield", reads=("collapse.K", "collapse.distances", "collapse.threshold"))
def _collapse_meanfield(settings, deps, ctx):
    """Mean-field life times against the distance, beside the bottleneck law."""
    v = settings["collapse"]
    b = bottleneck(v["K"])
    thr = _threshold(v, b)
    rows = []
    for d in sorted(v["distances"], reverse=True):
        dmu = b.mu_sn * d
        T = reduced_lifetime(v["K"], b.mu_sn - dmu, threshold=thr)
        rows.append(dict(distance=d, mu=b.mu_sn - dmu, lifetime=T, bottleneck=b.prefactor / math.sqrt(dmu),
                         ratio=T * math.sqrt(dmu) / b.prefactor))
    t = pd.DataFrame(rows)
    small = t.nsmallest(3, "distance")
    exponent = float(np.polyfit(np.log(small.distance), np.log(small.lifetime), 1)[0])
    return {"table": t, "mu_sn": b.mu_sn, "a": b.a, "b": b.b, "prefactor": b.prefactor, "x_sn": b.x.tolist(),
            "threshold": thr, "exponent": exponent}


@stage("collapse_chain", reads=("collapse.K", "collapse.distances", "collapse.threshold", "collapse.chain_N"))
def _collapse_chain(settings, deps, ctx):
    """Exact mean life times of the chain from (N, 0, ..., 0), and at the fold itself."""
    v = settings["collapse"]
    K = v["K"]
    b = bottleneck(K)
    thr = _threshold(v, b)
    rows = []
    for N in v["chain_N"]:
        need = thr * N
        for d in [0.0] + sorted(v["distances"], reverse=True):
            mu = b.mu_sn * (1.0 - d)
            start = [N] + [0] * (K - 1)
            r = mfpt(compartments(K, SimplifiedFlux(N, mu)), start, lambda st, need=need: st[:, 0] <= need)
            rows.append(dict(N=N, distance=d, mu=mu, lifetime=N * r.mfpt, residual=r.residual, seconds=r.seconds))
    t = pd.DataFrame(rows)
    fold = t[t.distance == 0.0].sort_values("N")
    return {"table": t, "fold_growth_exponent": _growth_exponent(fold.N.to_numpy(float), fold.lifetime.to_numpy())}


def _growth_exponent(N, T):
    """p of ``T = A N^p + C`` through the three largest N (the constant C, the time to
    reach the ghost and to leave it, would bias a plain log-log slope); nan if it is not
    determined."""
    if len(N) < 3:
        return math.nan
    (n1, n2, n3), (t1, t2, t3) = N[-3:], T[-3:]
    ratio = (t3 - t2) / (t2 - t1)

    def f(p):
        return (n3 ** p - n2 ** p) / (n2 ** p - n1 ** p) - ratio
    try:
        return float(brentq(f, 1e-3, 3.0))
    except ValueError:
        return math.nan


@stage("collapse_discs", reads=("system", "discs.tc", "discs.v_elastic", "collapse.K", "collapse.threshold",
                                "collapse.disc_N", "collapse.disc_h", "collapse.disc_replicas", "collapse.disc_t_max",
                                "collapse.disc_sample_dt", "collapse.seed"))
def _collapse_discs(settings, deps, ctx):
    """Disc runs from every disc in compartment 0 until it holds at most threshold N
    (or ``disc_t_max``), beside the mean-field life time with the paper's rates."""
    v, d = settings["collapse"], settings["discs"]
    s = system_of(settings)
    K, N, reps = v["K"], v["disc_N"], v["disc_replicas"]
    thr = _threshold(v, bottleneck(K))
    stop = int(math.floor(thr * N))
    seeds = replica_seeds(v["seed"], len(v["disc_h"]) * reps)
    start = [N] + [0] * (K - 1)
    args = [(s.params(), N, K, [(h, v["disc_t_max"])], start, stop, v["disc_sample_dt"], d["tc"], d["v_elastic"],
             seeds[i * reps + k], ctx.cache) for i, h in enumerate(v["disc_h"]) for k in range(reps)]
    runs = ctx.map(compartment_run, args)
    rows = []
    for i, h in enumerate(v["disc_h"]):
        mine = runs[i * reps:(i + 1) * reps]
        life = np.array([r["stopped"] if r["stopped"] is not None else np.nan for r in mine], dtype=float)
        done = life[np.isfinite(life)]
        mf = cluster_lifetime(compartments(K, HydroFlux(s, N, h)), thr)
        rows.append(dict(h=h, collapsed=int(done.size), censored=int(reps - done.size),
                         disc_lifetime=float(done.mean()) if done.size else math.nan,
                         disc_lifetime_se=float(done.std(ddof=1) / math.sqrt(done.size)) if done.size > 1 else math.nan,
                         meanfield_paper_rates=mf, cpu_time=sum(r["cpu_time"] for r in mine)))
    return {"table": pd.DataFrame(rows), "threshold": thr, "t_max": v["disc_t_max"]}
