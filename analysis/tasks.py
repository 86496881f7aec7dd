"""Long tasks inside stages: one disc simulation per task, resumable.

Three kinds: :func:`disc_run` (a free two-compartment run, the disc sweeps),
:func:`window_run` (a run held in a window of n_left, the windowed rates) and
:func:`compartment_run` (K compartments through a schedule of slit heights, optionally
until a cluster collapses). They live here,
apart from the stages that use them, so that a change to how a stage reads their results
does not invalidate the simulations themselves (a task's cache key hashes the code of
this module and what it imports).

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

import numpy as np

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


def _lookup(cache, kind, desc, seed):
    """(path of the result, checkpoint path, the finished result or None) of a task
    described by ``desc`` and its seed."""
    done, ckpt = task_cache(cache, kind, desc | {"seed": [seed.entropy, list(seed.spawn_key)]}, __name__)
    return done, ckpt, load_result(done)


def _keep(done, ckpt, result):
    """Store a finished task's result and drop its checkpoint."""
    store_result(done, result)
    if ckpt is not None:
        ckpt.unlink(missing_ok=True)
    return result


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
    done, ckpt, hit = _lookup(cache, "disc-run", {"system": params, "N": N, "h": h, "t_warmup": t_warmup,
                                                  "t_run": t_run, "sample_dt": sample_dt, "tc": tc,
                                                  "v_elastic": v_elastic}, seed)
    if hit is not None:
        return hit
    c0 = time.process_time()
    sim = _resume(ckpt)
    if sim is None:
        sim = new_disc_simulation(params, N, h, sample_dt, tc, v_elastic, seed)
    # <=: a kill between the warm-up's last checkpoint and the one after the reset leaves
    # a checkpoint at t_warmup without the reset; resetting again at t_warmup is a no-op
    if sim.t <= t_warmup:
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
    return _keep(done, ckpt, result)


def window_run(args):
    """One window: a two-compartment run held in [lo, hi], started at the centre of the
    window and measured by ``particles.rates.window_chunks`` (per chunk and occupation of
    the window, the attempts of each side and the time spent there)."""
    (params, N, h, lo, hi, c_lo, c_hi, target, t_warmup, chunk, t_max, tc, v_elastic, seed, cache) = args
    desc = {"system": params, "N": N, "h": h, "window": [lo, hi], "centre": [c_lo, c_hi], "attempts": target,
            "t_warmup": t_warmup, "chunk": chunk, "t_max": t_max, "tc": tc, "v_elastic": v_elastic,
            "seed": [seed.entropy, list(seed.spawn_key)]}
    done, _ = task_cache(cache, "window-run", desc, __name__)
    hit = load_result(done)
    if hit is not None:
        return hit
    from particles import Simulation
    from particles.rates import window_chunks
    from reduced import System

    system = System(**params)
    kw = {} if v_elastic is None else {"v_elastic": v_elastic}
    c0 = time.process_time()
    sim = Simulation(system, N, h, rng=seed, tc=tc, sample_dt=0.0, n_left=(c_lo + c_hi) // 2, window=(lo, hi),
                     T0=system.T_inf(N / system.W / 2), **kw)
    if t_warmup > 0:
        sim.run(t=t_warmup, progress=False)
    chunks = window_chunks(sim, (lo, hi), (c_lo, c_hi), target, chunk, t_max)
    result = {"window": (lo, hi), "centre": (c_lo, c_hi), "chunks": chunks, "t": sim.t,
              "pair_collisions": sim.counts["pair"], "cpu_time": time.process_time() - c0}
    store_result(done, result)
    return result


def compartment_run(args):
    """One run of K compartments in a row through a schedule of slit heights.

    ``schedule`` is a list of (h, duration): the slits sit at h for that long, then move
    (``Simulation.set_h``). The occupations are recorded every ``sample_dt``. With
    ``collapse`` = c set, the run also stops at the first crossing after which
    compartment 0 holds at most c discs (a cluster's collapse); the result's ``stopped``
    is then the time it happened, or None if the schedule ended first. The start has
    ``n_initial`` discs per compartment (None: as even as possible) with velocities at
    the constant-temperature estimate of an evenly filled compartment.
    """
    params, N, K, schedule, n_initial, collapse, sample_dt, tc, v_elastic, seed, cache = args
    done, ckpt, hit = _lookup(cache, "compartment-run", {
        "system": params, "N": N, "K": K, "schedule": [list(map(float, s)) for s in schedule],
        "n_initial": n_initial, "collapse": collapse, "sample_dt": sample_dt, "tc": tc, "v_elastic": v_elastic}, seed)
    if hit is not None:
        return hit
    from particles import Simulation
    from reduced import System

    c0 = time.process_time()
    sim = _resume(ckpt)
    if sim is None:
        system = System(**params)
        kw = {} if v_elastic is None else {"v_elastic": v_elastic}
        sim = Simulation(system, N, schedule[0][0], K=K, rng=seed, tc=tc, sample_dt=sample_dt,
                         n_initial=n_initial, T0=system.T_inf(N / system.W / K), **kw)
    stop = None if collapse is None else (lambda n: n[0] <= collapse)
    stopped = None
    end = 0.0
    for h, duration in schedule:
        end += duration
        if sim.t >= end:
            continue
        if not np.allclose(sim.heights, h):
            sim.set_h(h)
        sim.run(until=end, stop_when=stop, progress=False, checkpoint=ckpt)
        if stop is not None and stop(sim.n_k):
            stopped = sim.t
            break
    occ = sim.occupations
    result = {"N": N, "K": K, "schedule": schedule, "t": occ.t.to_numpy(),
              "n_k": occ[[f"N_{k}" for k in range(K)]].to_numpy(), "stopped": stopped,
              "counts": dict(sim.counts), "info": sim.info, "cpu_time": time.process_time() - c0}
    return _keep(done, ckpt, result)
