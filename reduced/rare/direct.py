"""Brute force, the reference forward flux sampling is checked against: independent runs
from eps_start until eps >= eps_target, their mean duration and its standard error."""

from dataclasses import dataclass
import math
import time

import numpy as np

from reduced.core.switching import FirstPassage
from reduced.core.validation import check_memory, check_work, integer

from .dynamics import STATE_BYTES, option, run
from .splitting import endpoints, root_sequence


@dataclass(frozen=True, kw_only=True)
class DirectResult(FirstPassage):
    """Direct first-passage simulation (``method = "direct"``): ``mfpt`` with standard
    error ``stderr`` (sd / sqrt(count)) from ``count`` independent passages.

    Attributes
    ----------
    times : ndarray, shape (count,)
        The passage times.
    eps_start, eps_target : float
        Start state and target.
    work, cpu_time, wall_time, seed
        As in :class:`~reduced.core.switching.FirstPassage`.
    """

    times: np.ndarray
    eps_start: float
    eps_target: float
    method: str = "direct"


def direct_mfpt(dynamics, eps_start=None, eps_target=None, *, n_runs=100, rng=None):
    """Brute force: ``n_runs`` independent runs from eps_start until eps >= eps_target.

    Feasible only when the MFPT is small; the reference :func:`splitting_mfpt` is
    compared with in the scenes. A dynamics that can tell how long a passage takes
    (``expected_work``: the chain from its exact MFPT, the Langevin equation from the
    Fokker-Planck one) is refused up front when the runs would exceed the work limit or
    the trials' own cap.

    Parameters
    ----------
    dynamics : flux model or Dynamics
        As for :func:`splitting_mfpt`.
    eps_start, eps_target : float, optional
        Start and target, -1/2 <= eps_start < eps_target <= 1/2 (default the stable
        states -eps*, +eps*).
    n_runs : int
        Independent passages (>= 2).
    rng : None, int, SeedSequence or Generator
        Source of the streams.

    Returns
    -------
    DirectResult
    """
    dyn, A, B = endpoints(dynamics, eps_start, eps_target)
    n_runs = integer("n_runs", n_runs, lo=2)
    check_memory(STATE_BYTES * float(n_runs), f"n_runs = {n_runs}")
    per_run = option(dyn, "expected_work")(A, B)
    if per_run is not None:
        cap = getattr(dyn, "max_events", getattr(dyn, "max_steps", math.inf))
        if per_run > cap:
            raise ValueError(f"eps_start, eps_target: a passage from {A:g} to {B:g} takes about {per_run:.3g} "
                             f"events or steps, beyond the dynamics' cap of {cap:g} per trial; direct runs are "
                             "for short passages (use splitting_mfpt)")
        check_work(n_runs * per_run, f"n_runs = {n_runs} passages from eps_start = {A:g} to eps_target = {B:g}",
                   "use splitting_mfpt")
    root, info = root_sequence(rng)
    c0, w0 = time.process_time(), time.perf_counter()
    tr = run(dyn, dyn.initial(A, n_runs), -math.inf, B, dyn.streams(root), "direct runs")
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    t = np.asarray(tr.elapsed, dtype=float)
    return DirectResult(mfpt=float(t.mean()), stderr=float(t.std(ddof=1) / math.sqrt(t.size)), count=int(t.size),
                        work=int(tr.work), cpu_time=cpu, wall_time=wall, seed=info, times=t, eps_start=A,
                        eps_target=B)
