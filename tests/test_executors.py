"""The same seed gives the same tables whichever executor ran the replicas."""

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


def test_serial_and_process_pool_agree(tmp_path):
    serial, _ = _run(tmp_path, "serial", max_workers=1)
    pooled, _ = _run(tmp_path, "pool", max_workers=2)
    assert serial == pooled


def test_dask_cluster_agrees_with_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    local, _ = _run(tmp_path, "local", max_workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        on_dask, _ = _run(tmp_path, "dask", scheduler=cluster.scheduler_address)
    assert local == on_dask
    # and a different seed does change the tables (the comparison has power)
    other = SCENE.replace("seed = 99", "seed = 100")
    (tmp_path / "scene.toml").write_text(other)
    rec = run_mod.run_scene(tmp_path / "scene.toml", tmp_path / "other", cache=False, max_workers=1)
    assert (tmp_path / "other" / "hopping_eps.csv").read_text() != local
