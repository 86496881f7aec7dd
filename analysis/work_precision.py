"""Error against run time: every method on every estimator, as a tidy table.

For a flux model, an estimator (``reduced.core.estimators``) and a list of methods with their
budgets, each run gives one row: the CPU time, the estimate, its batch-means standard
error, the exact value of the method's own model (chain for Gillespie, diffusion for the
Langevin integrators), the error against it (numerical bias plus sampling) and against
the chain (which adds the diffusion approximation's own error). Rows at several dt for
one integrator give the Langevin bias against dt.
"""

import numpy as np
import pandas as pd

from reduced.chain import gillespie, langevin
from reduced.chain.exact.asymptotics import hysteresis_threshold
from reduced.chain.exact.reference import exact_value
from reduced.core.estimators import batch_means, mfpt_estimate

COLUMNS = ["estimator", "method", "dt", "t_end", "n_replicas", "cpu_time", "estimate", "se",
           "exact_own", "error_own", "exact_chain", "error_chain", "z", "seed"]


def _run(model, method, dt, t_end, dt_sample, n_replicas, seed, eps_in):
    if method in ("ssa", "tau-leap"):
        return gillespie.simulate(model, t_end, dt_sample, n_replicas=n_replicas, rng=seed,
                                  method=method, eps_in=eps_in, progress=False)
    return langevin.simulate(model, t_end, dt, dt_sample, method=method, n_replicas=n_replicas,
                             rng=seed, eps_in=eps_in, progress=False)


def error_vs_time(model, estimator, runs, *, dt_sample, seed=0, n_replicas=2, eps_in=None,
                  discard=20, n_batches=20):
    """One row per (method, dt, t_end) in ``runs``.

    Parameters
    ----------
    model : flux model
    estimator : str
        One of ``reduced.core.estimators.ESTIMATORS``.
    runs : list of (method, dt, t_end)
        ``method`` as in ``gillespie.simulate`` ("ssa", "tau-leap") or
        ``langevin.simulate`` ("em", "weak2", "sdeint-euler", ...); ``dt`` None for
        the chain.
    dt_sample : float
        Sampling interval of the stationary estimators.
    seed : int
        Base seed; run i uses ``SeedSequence(seed).spawn(len(runs))[i]``.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`.
    """
    if estimator == "mfpt" and eps_in is None:
        eps_in = hysteresis_threshold(model)
        if eps_in is None:
            raise ValueError("the model has no asymmetric states: no switching to time")
    exact_chain = exact_value(model, estimator, of="chain", eps_in=eps_in)
    exact_diff = exact_value(model, estimator, of="diffusion", eps_in=eps_in)
    seeds = np.random.SeedSequence(seed).spawn(len(runs))
    rows = []
    for (method, dt, t_end), ss in zip(runs, seeds):
        r = _run(model, method, dt, t_end, dt_sample, n_replicas, ss, eps_in if estimator == "mfpt" else None)
        if estimator == "mfpt":
            fp = mfpt_estimate(r.switching)
            est, se = fp.mfpt, fp.stderr
        else:
            est, se = batch_means(r.eps, estimator, n_batches=n_batches, discard=discard)
        own = exact_chain if method in ("ssa", "tau-leap") else exact_diff
        rows.append(dict(estimator=estimator, method=method, dt=np.nan if dt is None else dt, t_end=t_end,
                         n_replicas=n_replicas, cpu_time=r.cpu_time, estimate=est, se=se,
                         exact_own=own, error_own=est - own, exact_chain=exact_chain,
                         error_chain=est - exact_chain, z=(est - own) / se if se > 0 else np.nan,
                         seed=str(ss.entropy) + ":" + ",".join(map(str, ss.spawn_key))))
    return pd.DataFrame(rows, columns=COLUMNS)
