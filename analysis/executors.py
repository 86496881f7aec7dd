"""Where replicas and parameter points run: a ``concurrent.futures``-style executor.

Local processes by default; a Dask distributed cluster when a scheduler address is given
(``pip install "sanddemon[dask]"``). Tasks carry their own seeds (children of one
``SeedSequence``, fixed by the task's index), so results do not depend on which executor
or worker ran them.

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


@contextmanager
def executor(scheduler=None, max_workers=None, timeout=CONNECT_TIMEOUT):
    """Yield an object with ``.map(func, *iterables)`` (ordered results), or None for
    serial execution in this process (``max_workers=1``)."""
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
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        yield pool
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
