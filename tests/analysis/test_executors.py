"""The same seed gives the same tables whichever executor ran the replicas, and the
report says which executor and which worker ran each."""

import os
import socket

import pytest

from analysis import run as run_mod

SCENE = """
name = "t-hopping"
outputs = ["hopping"]
[hopping]
model = "simplified"
N = 30
mu = 5.0
t_end = 500.0
dt_sample = 1.0
n_replicas = 3
seed = 99
"""


def _run(tmp_path, tag, **kw):
    p = tmp_path / "scene.toml"
    p.write_text(SCENE)
    rec = run_mod.run_scene(p, tmp_path / tag, cache=False, progress=False, **kw)
    return (tmp_path / tag / "hopping_eps.csv").read_text(), rec


def _executor_section(tmp_path, tag):
    """(first line of the report's Executor section, {task index: worker} of the
    scene's one map of replicas)."""
    report = (tmp_path / tag / "report.md").read_text()
    section = report.split("## Executor\n\n", 1)[1].split("\n## ", 1)[0]
    (line,) = [x for x in section.splitlines() if x.startswith("- `_replica_task`")]
    head, _, ran = line.partition("): ")
    assert head.endswith("(3 tasks"), line
    by_index = {}
    for part in ran.split("; "):
        worker, _, indices = part.rpartition(": ")
        for rng in indices.split(", "):
            lo, _, hi = rng.partition("-")
            for k in range(int(lo), int(hi or lo) + 1):
                assert k not in by_index, line  # each task ran once
                by_index[k] = worker
    assert sorted(by_index) == [0, 1, 2], line
    return section.splitlines()[0], by_index


def test_serial_and_process_pool_agree(tmp_path):
    serial, _ = _run(tmp_path, "serial", max_workers=1)
    pooled, _ = _run(tmp_path, "pool", max_workers=2)
    assert serial == pooled
    # the reports say where each replica ran: this process, or two others
    me = f"{socket.gethostname()} pid {os.getpid()}"
    head, ran = _executor_section(tmp_path, "serial")
    assert head.startswith("Executor: serial") and f"1 worker: {me} (" in head, head
    assert set(ran.values()) == {me}
    head, ran = _executor_section(tmp_path, "pool")
    assert head.startswith("Executor: 2 local worker processes") and "; 2 workers" in head, head
    assert me not in ran.values() and all(w.startswith(f"{socket.gethostname()} pid ") for w in ran.values())
    assert all(f"{w} (1 thread)" in head for w in ran.values()), head


def test_dask_cluster_agrees_with_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    local, _ = _run(tmp_path, "local", max_workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        on_dask, _ = _run(tmp_path, "dask", scheduler=cluster.scheduler_address)
        workers = {w.worker_address for w in cluster.workers.values()}
    assert local == on_dask
    # the report names the scheduler, its workers with their threads, and where each task ran
    head, ran = _executor_section(tmp_path, "dask")
    assert head.startswith(f"Executor: Dask distributed, scheduler {cluster.scheduler_address}; 2 workers, "
                           "2 threads in all"), head
    assert all(f"{w} (1 thread)" in head for w in workers), head
    assert set(ran.values()) <= workers
    # and a different seed does change the tables (the comparison has power)
    other = SCENE.replace("seed = 99", "seed = 100")
    (tmp_path / "scene.toml").write_text(other)
    rec = run_mod.run_scene(tmp_path / "scene.toml", tmp_path / "other", cache=False, max_workers=1)
    assert (tmp_path / "other" / "hopping_eps.csv").read_text() != local


# -- a scheduler address that is not a Dask scheduler: one clear error, quickly ------------

import threading  # noqa: E402
import time  # noqa: E402

from analysis.executors import executor, probe_scheduler  # noqa: E402


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_refused_connection_is_one_error_naming_the_address():
    port = _free_port()
    t = time.monotonic()
    with pytest.raises(ValueError, match=f"127.0.0.1:{port}.*refused"):
        with executor(f"tcp://127.0.0.1:{port}", timeout=5.0):
            pass
    assert time.monotonic() - t < 5.0


def test_a_port_that_never_answers_times_out():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)  # the kernel completes the connection; nobody ever writes
        addr = "tcp://127.0.0.1:%d" % server.getsockname()[1]
        t = time.monotonic()
        with pytest.raises(ValueError, match="no Dask scheduler answered at .* within 0.5 s"):
            probe_scheduler(addr, timeout=0.5)
        assert time.monotonic() - t < 3.0


def test_a_service_that_speaks_another_protocol_is_refused_without_reading_its_length():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)

        def banner():
            conn, _ = server.accept()
            with conn:
                conn.sendall(b"SSH-2.0-OpenSSH_9.2\r\n")  # what a server that speaks first sends
                time.sleep(0.5)

        th = threading.Thread(target=banner, daemon=True)
        th.start()
        with pytest.raises(ValueError, match="does not speak the Dask protocol"):
            probe_scheduler("127.0.0.1:%d" % server.getsockname()[1], timeout=2.0)
        th.join()


def test_a_malformed_address_is_refused():
    with pytest.raises(ValueError, match="not an address"):
        probe_scheduler("tcp://localhost:notaport")
