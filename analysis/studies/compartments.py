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

from reduced.compartments import bifurcation_mu, cluster_fraction_distribution, saddle_node_mu
from reduced.models import SimplifiedFlux

from ..scene import Field, register_section
from ..stages import stage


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
}, "K compartments in a row: bifurcation diagram, exact stationary law, chain and discs", rules=(_mu_rule,))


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
