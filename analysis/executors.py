"""Where replicas and parameter points run: a ``concurrent.futures``-style executor.

Local processes by default; a Dask distributed cluster when a scheduler address is given
(``pip install "sanddemon[dask]"``). Tasks carry their own seeds (children of one
``SeedSequence``, fixed by the task's index), so results do not depend on which executor
or worker ran them.
"""

from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
import multiprocessing
import os


def _single_threaded():
    # one numba thread per worker process: the processes are the parallelism
    import numba
    numba.set_num_threads(1)


@contextmanager
def executor(scheduler=None, max_workers=None):
    """Yield an object with ``.map(func, *iterables)`` (ordered results), or None for
    serial execution in this process (``max_workers=1``)."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - depends on the extra
            raise ValueError("executor.scheduler needs dask[distributed]: pip install 'sanddemon[dask]'") from None
        client = Client(scheduler)
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    workers = max_workers or min(4, os.cpu_count() or 1)
    if workers == 1:
        yield None
        return
    # spawn, not fork: numba's OpenMP threading layer forbids fork() after use
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_single_threaded) as pool:
        yield pool


def replica_seeds(seed, n):
    """``n`` independent child seeds of ``SeedSequence(seed)`` (fixed by index)."""
    import numpy as np
    return np.random.SeedSequence(seed).spawn(n)


def map_replicas(ctx, func, seed, n, *args):
    """``[func(child_seed_i, *args) for i in range(n)]`` on the context's executor."""
    seeds = replica_seeds(seed, n)
    return ctx.map(func, seeds, *[[a] * n for a in args])
