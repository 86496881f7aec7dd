"""Long tasks inside stages: one disc simulation per task, resumable.

A task is a plain function of picklable arguments, so it runs in a worker process or on
a Dask cluster alike. Its finished result is stored in the cache (``stages.task_cache``:
keyed by its description and the code that runs it) and, while it runs, it writes
checkpoints (``particles.Simulation.save``) every few minutes of wall time, so an
interrupted scene loses at most that much of each running task. A checkpoint that cannot
be read (truncated by a kill, altered, foreign) is discarded and the task starts afresh;
a finished result failing its checksum is recomputed.
"""

import time
import warnings
import zipfile

from .stages import load_result, store_result, task_cache

# What reading a damaged checkpoint can raise before particles validates its files.
_BAD_CHECKPOINT = (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile)


def _resume(ckpt):
    """The simulation saved at ``ckpt``, or None (absent; or unreadable: deleted)."""
    from particles import Simulation

    if ckpt is None or not ckpt.exists():
        return None
    try:
        return Simulation.load(ckpt)
    except _BAD_CHECKPOINT as err:
        warnings.warn(f"discarding the unreadable checkpoint {ckpt.name} ({type(err).__name__}: {err}); "
                      "the task starts afresh", RuntimeWarning, stacklevel=2)
        ckpt.unlink(missing_ok=True)
        return None


def new_disc_simulation(params, N, h, sample_dt, tc, v_elastic, seed):
    """The two-compartment simulation every disc task starts from: Gaussian velocities at
    the constant-temperature estimate T_inf of a half-full compartment (paper eq. const)."""
    from particles import Simulation
    from reduced import System

    system = System(**params)
    kw = {} if v_elastic is None else {"v_elastic": v_elastic}
    return Simulation(system, N, h, rng=seed, tc=tc, sample_dt=sample_dt, T0=system.T_inf(N / system.W / 2), **kw)


def disc_run(args):
    """Run one two-compartment simulation: a warm-up of ``t_warmup`` (then the averages
    are reset) and ``t_run`` of measurement, eps sampled every ``sample_dt``. Returns the
    eps series, the measured crossings, counts and run information."""
    params, N, h, t_warmup, t_run, sample_dt, tc, v_elastic, seed, cache = args
    desc = {"system": params, "N": N, "h": h, "t_warmup": t_warmup, "t_run": t_run, "sample_dt": sample_dt,
            "tc": tc, "v_elastic": v_elastic, "seed": [seed.entropy, list(seed.spawn_key)]}
    done, ckpt = task_cache(cache, "disc-run", desc, __name__)
    hit = load_result(done)
    if hit is not None:
        return hit
    c0 = time.process_time()
    sim = _resume(ckpt)
    if sim is None:
        sim = new_disc_simulation(params, N, h, sample_dt, tc, v_elastic, seed)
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
