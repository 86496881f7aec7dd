"""What ``gillespie.simulate`` and ``langevin.simulate`` share: the checks of the run's
length, replicas, switching threshold and buffers, the memory and work a call implies
(checked before anything is allocated or seeded), the recording arrays, the loop that
runs a kernel in chunks (so that Ctrl-C and a progress bar get their turn) and the
switching entries it returns.
"""

from dataclasses import dataclass
import math

import numpy as np

from reduced.core import recording
from reduced.core._recording import HISTOGRAM, SAMPLES, Recording
from reduced.core._switching import Switching
from reduced.core.switching import SwitchingEvents
from reduced.core.validation import check_memory, check_work, flag, integer, positive, real

from .exact.asymptotics import hysteresis_threshold

SWITCH_ENTRIES = 2**22  # default switching-buffer entries over all replicas (9 B each: 36 MiB)
MAX_SWITCHES = 100_000  # default entries per replica when there are few replicas
CHUNK = 2**24  # events or steps per kernel call over all replicas: 0.1-0.5 s on one core
MIN_CHUNK = 2**10  # per replica and call, whatever the number of replicas
PROGRESS_DELAY = 1.0  # seconds before a progress bar appears (short runs show none)
REPLICA_WORK = 1000  # a replica's set-up (seed spawn, state, buffers) in events' worth
CARRY_BYTES = 128  # per replica: the kernels' carried state, generator state, counters


def run_length(t_end, dt_sample):
    """Validated (t_end, dt_sample): both > 0, dt_sample <= t_end."""
    t_end = positive("t_end", t_end)
    dt_sample = positive("dt_sample", dt_sample)
    if dt_sample > t_end:
        raise ValueError(f"dt_sample must lie in (0, t_end={t_end:g}], got {dt_sample!r}")
    return t_end, dt_sample


def replicas(n_replicas):
    return integer("n_replicas", n_replicas, lo=1)


def threshold(eps_in, model):
    """The hysteresis threshold: "auto" is ``switching.hysteresis_threshold(model)`` (None
    without a flux model or below the bifurcation), None records no entries, else a float
    in (0, 1/2)."""
    if isinstance(eps_in, str) and eps_in == "auto":
        return None if model is None else hysteresis_threshold(model)
    if eps_in is None:
        return None
    if isinstance(eps_in, str):
        raise ValueError(f"eps_in must be 'auto', None or a float in (0, 1/2), got {eps_in!r}")
    return real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True)


def switch_capacity(max_switches, n_replicas, eps_in):
    """Entries kept per replica: ``max_switches`` (validated), by default 100000 or fewer
    so that all buffers hold at most :data:`SWITCH_ENTRIES`; 1 when none are recorded."""
    if max_switches is None:
        cap = max(64, min(MAX_SWITCHES, SWITCH_ENTRIES // n_replicas))
    else:
        cap = integer("max_switches", max_switches, lo=1)
    return cap if eps_in is not None else 1


def progress_flag(progress):
    return flag("progress", progress)


def bar(progress, total, unit):
    """A tqdm bar that appears after :data:`PROGRESS_DELAY` seconds, or None."""
    if not progress:
        return None
    from tqdm.auto import tqdm
    return tqdm(total=total, unit=unit, delay=PROGRESS_DELAY, leave=False)


def check_memory_bytes(nbytes, what):
    """``validation.check_memory`` for a table or grid sized by ``what``."""
    check_memory(nbytes, what)


@dataclass(frozen=True, kw_only=True)
class RunResult:
    """What every simulation of the chain or the Langevin equation returns (two or K
    compartments): the fields below, and those of its own kind (``ChainResult``,
    ``LangevinResult``).

    Attributes
    ----------
    t : ndarray, shape (n_samples,), or None
        Sampling times (None with ``record="histogram"``); a continued run of K
        compartments goes on from its start's time.
    method : str
        The method that ran.
    seed : SeedInfo or None
        Where the replicas' streams came from (``seed.replica(i)`` for replica i; None
        when a Langevin integrator ran on injected ``dW`` and used no random numbers).
    cpu_time, wall_time : float
        Process CPU time (all threads) and wall time of the kernel calls, seconds
        (compilation excluded when the kernel was already compiled or cached).
    summary : recording.Summary or None
        The reduced record (``record="histogram"``), else None.
    dt_sample : float
        Sampling interval.
    n_samples : int
        Samples per replica.
    """

    t: object
    method: str
    seed: object
    cpu_time: float
    wall_time: float
    summary: object = None
    dt_sample: float = math.nan
    n_samples: int = 0


class Plan:
    """The arrays a run allocates, sized and checked before any of them exists.

    ``n_columns`` is the histogram's width and ``sample_bytes`` the bytes one kept sample
    costs (the chain keeps counts and converts them to eps: 16); ``fixed_bytes`` what
    the run needs whatever the replicas (rate or drift tables)."""

    def __init__(self, n_replicas, n_samples, cap, hist, n_columns, sample_bytes, fixed_bytes=0.0, fixed_what=""):
        self.n_replicas, self.n_samples, self.cap, self.hist = n_replicas, n_samples, cap, hist
        self.n_columns = n_columns
        nbytes = fixed_bytes + n_replicas * (CARRY_BYTES + 9.0 * cap)
        what = [f"n_replicas = {n_replicas}", f"max_switches = {cap}"]
        if hist is None:
            nbytes += float(sample_bytes) * n_replicas * n_samples
            what.insert(0, f"t_end / dt_sample = {n_samples - 1:.3g} samples")
            hint = "record='histogram' keeps a summary whose size does not grow with t_end"
        else:
            nbytes += recording.summary_bytes(n_replicas, n_columns, hist.n_blocks)
            what.append(f"record with {n_columns} bins and {hist.n_blocks} blocks")
            hint = ""
        if fixed_what:
            what.append(fixed_what)
        check_memory(nbytes, ", ".join(what), hint)
        self.bounds = None if hist is None else recording.block_bounds(n_samples, hist)

    def arrays(self, dtype):
        """(mode, out, hist, mom, bounds) for the kernels; unused ones are 1-element."""
        R = self.n_replicas
        if self.hist is None:
            return (SAMPLES, np.empty((R, self.n_samples), dtype=dtype), np.zeros((1, 1), np.int64),
                    np.zeros((1, 1, 4)), np.zeros(2, np.int64))
        return (HISTOGRAM, np.empty((1, 1), dtype=dtype), np.zeros((R, self.n_columns), np.int64),
                np.zeros((R, self.hist.n_blocks, 4)), self.bounds)

    def recording(self, dtype, shift, mid, edges=None):
        """The kernels' ``Recording``: :meth:`arrays`, the block sums' shift, the centre of
        |x - mid| and the histogram's edges (a placeholder where the bins are counts)."""
        return Recording(*self.arrays(dtype), shift, mid, np.zeros(2) if edges is None else edges)

    def switch_buffers(self):
        R = self.n_replicas
        return np.empty((R, self.cap)), np.empty((R, self.cap), dtype=np.int8)

    def switching(self, lo, hi):
        """The kernels' ``Switching``: thresholds lo, hi and fresh buffers."""
        return Switching(lo, hi, *self.switch_buffers())


def check_run_work(units, what):
    """Refuse a run expected to take more than the work limit (``validation.check_work``)."""
    check_work(units, what, "shorten the run or use fewer replicas")


def chunk(n_replicas):
    """Events or steps per replica and kernel call."""
    return max(CHUNK // n_replicas, MIN_CHUNK)


def run_chunks(call, done, total, progress, unit):
    """Call ``call()`` (a kernel chunk; returns the replicas not yet finished) until it
    returns 0. Between calls Python handles signals (KeyboardInterrupt) and the progress
    bar shows ``done()`` out of ``total`` (tqdm, after :data:`PROGRESS_DELAY` s)."""
    b = bar(progress, total, unit)
    try:
        while call():
            if b is not None:
                b.update(done() - b.n)
    finally:
        if b is not None:
            b.close()


def switching_events(eps_in, sw_t, sw_w, counts, t_end, scale=1.0):
    """The SwitchingEvents of the kernels' buffers (times divided by ``scale``); None when
    no threshold was given."""
    if eps_in is None:
        return None
    cap = sw_t.shape[1]
    m = np.minimum(counts, cap)
    return SwitchingEvents(eps_in, tuple(sw_t[r, : m[r]] / scale for r in range(sw_t.shape[0])),
                           tuple(sw_w[r, : m[r]].copy() for r in range(sw_t.shape[0])),
                           float(t_end), bool(np.all(counts <= cap)))

