"""Where replicas and parameter points run: a ``concurrent.futures``-style executor.

Local processes by default, this process alone for one worker, a Dask distributed
cluster when a scheduler address is given (``pip install "sanddemon[dask]"``). Tasks
carry their own seeds (children of one ``SeedSequence``, fixed by the task's index), so
results do not depend on which executor or worker ran them. The executor keeps a log of
which worker ran each task, and says what it is (kind, scheduler address, workers and
their threads) for the report of a run (:meth:`Executor.report`).

Local workers die with the process that started them: on Linux the kernel kills them
when it exits (``PR_SET_PDEATHSIG``), elsewhere a watchdog thread notices the new parent
within a second; they ignore Ctrl-C, which the parent turns into cancelling the pending
tasks and terminating the workers. A Dask address is probed before connecting: a refused
connection, a port that never answers and a service that does not speak Dask's protocol
each give one clear error within ``timeout`` seconds.
"""

from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
import ctypes
import multiprocessing
import os
import signal
import socket
import struct
import sys
import threading
import time

import numpy as np

CONNECT_TIMEOUT = 10.0  # seconds to reach a Dask scheduler
_PR_SET_PDEATHSIG = 1   # linux/prctl.h
_HANDSHAKE_MAX = 2**20  # a Dask handshake is a few hundred bytes; a larger length is not Dask


def _die_with_parent(parent):
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent-watchdog").start()


def _worker_init(parent):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    _die_with_parent(parent)
    import numba
    numba.set_num_threads(1)  # one numba thread per worker process: the processes are the parallelism


def probe_scheduler(address, timeout=CONNECT_TIMEOUT):
    """Check that a Dask scheduler listens at ``address`` (``tcp://host:port`` or
    ``host:port``) before handing it to ``distributed``: a Dask server sends its handshake
    as soon as a connection opens, so its first 8 bytes are a small frame length.
    Raises ValueError with one line naming the address otherwise. Other schemes (tls,
    inproc, ...) are not probed."""
    scheme, sep, rest = address.rpartition("://")
    if sep and scheme != "tcp":
        return
    host, _, port = rest.rpartition(":")
    try:
        port = int(port)
    except ValueError:
        raise ValueError(f"scheduler: {address!r} is not an address of the form tcp://host:port") from None
    host = host.strip("[]") or "localhost"
    try:
        with socket.create_connection((host, port), timeout=timeout) as s:
            s.settimeout(timeout)
            head = b""
            while len(head) < 8:
                chunk = s.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except ConnectionRefusedError:
        raise ValueError(f"scheduler: the connection to {address} was refused (no Dask scheduler there)") from None
    except (socket.timeout, TimeoutError):
        raise ValueError(f"scheduler: no Dask scheduler answered at {address} within {timeout:g} s") from None
    except OSError as err:
        raise ValueError(f"scheduler: cannot reach {address}: {err.strerror or err}") from None
    if len(head) < 8:
        raise ValueError(f"scheduler: {address} closed the connection without a Dask handshake")
    (n,) = struct.unpack("<Q", head)
    if n > _HANDSHAKE_MAX:
        raise ValueError(f"scheduler: {address} does not speak the Dask protocol (its first message claims "
                         f"{n} bytes)")


def worker_name():
    """Who runs this code: a Dask worker's address, else host and process id."""
    if "distributed" in sys.modules:  # only a Dask worker (or its client) has it loaded
        from distributed import get_worker
        try:
            return get_worker().address
        except ValueError:  # not inside a Dask task
            pass
    return f"{socket.gethostname()} pid {os.getpid()}"


class _Traced:
    """``func`` that also returns the name of the worker that ran it (picklable when
    ``func`` is, i.e. a module-level function)."""

    def __init__(self, func):
        self.func = func
        self.__name__ = getattr(func, "__name__", type(func).__name__)  # Dask names its tasks by it

    def __call__(self, *args):
        return worker_name(), self.func(*args)


def _ranges(indices):
    """``[0, 1, 2, 5]`` -> ``"0-2, 5"``."""
    out, start = [], None
    for i, k in enumerate(indices):
        if start is None:
            start = k
        if i + 1 == len(indices) or indices[i + 1] != k + 1:
            out.append(f"{start}" if k == start else f"{start}-{k}")
            start = None
    return ", ".join(out)


class Executor:
    """Where the tasks of a run go: ``.map(func, *iterables)`` like ``concurrent.futures``
    (submitted at once, results in order), over ``pool`` (a ``concurrent.futures``
    executor) or in this process (``pool`` None).

    Attributes
    ----------
    kind : {"serial", "processes", "dask"}
    scheduler : str
        The Dask scheduler's address ("" for the local kinds).
    maps : list of (str, list of str)
        One entry per call of ``map`` that returned its results: the function's name and
        the worker that ran each task, by the task's index.
    """

    def __init__(self, kind, pool=None, *, workers=1, scheduler="", client=None):
        self.kind, self.pool, self.scheduler = kind, pool, scheduler
        self._workers, self._client = workers, client
        self.maps = []

    def map(self, func, *iterables):
        """An iterator over ``func(*args)`` for the arguments taken in turn from
        ``iterables``, in order; which worker ran each task is logged in :attr:`maps`."""
        traced = _Traced(func)
        results = map(traced, *iterables) if self.pool is None else self.pool.map(traced, *iterables)
        ran = []
        self.maps.append((traced.__name__, ran))

        def values():
            for worker, value in results:
                ran.append(worker)
                yield value
        return values()

    def workers(self):
        """``(number of workers, threads of each: {worker: threads})``: a Dask worker's
        own thread count; a local task's numba threads (one in each worker process,
        all of this process's when serial). Local worker processes are named by the
        tasks they ran (host and pid)."""
        if self._client is not None:
            info = self._client.scheduler_info(n_workers=-1)["workers"]
            threads = {address: w.get("nthreads", 1) for address, w in sorted(info.items())}
            return len(threads), threads
        if self.pool is None:
            import numba
            return 1, {worker_name(): numba.get_num_threads()}
        seen = sorted({w for _, ran in self.maps for w in ran})
        return self._workers, {w: 1 for w in seen}

    def report(self):
        """Markdown: the executor, its scheduler, workers and threads, and which worker
        ran each task of the run."""
        n, threads = self.workers()
        what = {"serial": "serial, every task in this process",
                "processes": f"{n} local worker processes on {socket.gethostname()}, one numba thread each",
                "dask": f"Dask distributed, scheduler {self.scheduler}"}[self.kind]
        total = sum(threads.values())
        lines = [f"Executor: {what}; {n} worker{'s' * (n != 1)}"
                 + (f", {total} thread{'s' * (total != 1)} in all" if self.kind == "dask" else "")
                 + (": " + ", ".join(f"{w} ({k} thread{'s' * (k != 1)})" for w, k in threads.items())
                    if threads else "") + "."]
        if not any(ran for _, ran in self.maps):
            return lines[0] + " No task ran on it (its stages came from the cache or ran no tasks)."
        lines += ["", "Which worker ran each task (by the task's index in its map):", ""]
        for name, ran in self.maps:
            by_worker = {}
            for index, worker in enumerate(ran):
                by_worker.setdefault(worker, []).append(index)
            done = "; ".join(f"{w}: {_ranges(v)}" for w, v in by_worker.items())
            lines.append(f"- `{name}` ({len(ran)} task{'s' * (len(ran) != 1)}): {done}")
        return "\n".join(lines)


@contextmanager
def executor(scheduler=None, max_workers=None, timeout=CONNECT_TIMEOUT):
    """Yield an :class:`Executor`: on the Dask cluster at ``scheduler``, on
    ``max_workers`` local processes (default ``min(4, cores)``), or in this process
    (``max_workers=1``)."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - depends on the extra
            raise ValueError("executor.scheduler needs dask[distributed]: pip install 'sanddemon[dask]'") from None
        probe_scheduler(scheduler, timeout)
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as err:
            raise ValueError(f"scheduler: cannot connect to {scheduler}: {err}") from None
        try:
            yield Executor("dask", client.get_executor(), scheduler=scheduler, client=client)
        finally:
            client.close()
        return
    workers = max_workers or min(4, os.cpu_count() or 1)
    if workers == 1:
        yield Executor("serial")
        return
    # spawn, not fork: numba's OpenMP threading layer forbids fork() after use
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        yield Executor("processes", pool, workers=workers)
    except BaseException:
        # Ctrl-C or a failed task: drop what has not started and stop what runs now
        running = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in running:
            proc.terminate()
        raise
    else:
        pool.shutdown(wait=True)


def replica_seeds(seed, n):
    """``n`` independent child seeds of ``SeedSequence(seed)`` (fixed by index)."""
    return np.random.SeedSequence(seed).spawn(n)
