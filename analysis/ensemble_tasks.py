"""The long task of the ensemble method of the windowed rates: one weighted-ensemble
replica of the disc gas in bins of n_left (``particles.ensemble``), cached like the disc
tasks of ``analysis.tasks`` (keyed by its description and the code of this module and
what it imports). Kept apart from ``analysis.tasks`` so that the disc runs' cache keys
do not depend on it. A replica is not checkpointed half-way: it takes minutes, and
every finished replica is kept.
"""

import time

import numpy as np

from .stages import load_result, store_result, task_cache
from .tasks import new_disc_simulation


def ensemble_run(args):
    """One replica: a free run warmed up for ``t_warmup`` from n_left = N/2, then the
    weighted ensemble. Returns its weighted occupation times and jumps per block."""
    (params, N, h, tau, iterations, burn, bin_width, per_bin, t_warmup, perturbation, tc, v_elastic, seed,
     cache) = args
    desc = {"system": params, "N": N, "h": h, "tau": tau, "iterations": iterations, "burn": burn,
            "bin_width": bin_width, "per_bin": per_bin, "t_warmup": t_warmup, "perturbation": perturbation,
            "tc": tc, "v_elastic": v_elastic, "seed": [seed.entropy, list(seed.spawn_key)]}
    done, _ = task_cache(cache, "ensemble-run", desc, __name__)
    hit = load_result(done)
    if hit is not None:
        return hit
    from particles.ensemble import weighted_ensemble

    c0 = time.process_time()
    # explicit children: spawn() would depend on how often this SeedSequence spawned before
    sim_seed, we_seed = (np.random.SeedSequence(seed.entropy, spawn_key=tuple(seed.spawn_key) + (k,)) for k in (0, 1))
    sim = new_disc_simulation(params, N, h, 0.0, tc, v_elastic, sim_seed)
    if t_warmup > 0:
        sim.run(t=t_warmup, progress=False)
    res = weighted_ensemble(sim, tau=tau, iterations=iterations, burn=burn, bin_width=bin_width, per_bin=per_bin,
                            rng=we_seed, perturbation=perturbation)
    if not res.success:
        raise RuntimeError(f"weighted ensemble at h = {h}: {res.message}")
    result = {"blocks": res.blocks, "walkers": res.walkers, "splits": res.splits, "merges": res.merges,
              "seed": res.seed, "cpu_time": time.process_time() - c0}
    store_result(done, result)
    return result
