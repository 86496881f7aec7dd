"""The particle benchmark runs end to end on a small budget (its rates are not tested:
speed lives in the benchmark, not in the suite)."""

import math

from analysis import bench_particles


def test_bench_particles_small(capsys):
    rows = bench_particles.main(["--collisions", "5000", "--warmup", "2000",
                                 "--large-N", "900"])
    out = capsys.readouterr().out
    assert [(r["N"], r["K"]) for r in rows] == [(360, 2), (900, 2), (540, 3)]
    for r in rows:
        assert math.isfinite(r["pairs_per_s"]) and r["pairs_per_s"] > 0
        # about 20 per-disc arrays of 8 bytes plus the tree, cell heads and histograms;
        # K = 3 also keeps the pair-resolved tables: 3 (N + 1)^2 numbers per slit
        tables = 8 * 3 * (r["K"] - 1) * (r["N"] + 1) ** 2 if r["K"] > 2 else 0
        assert 160 < r["bytes_per_particle"] - tables / r["N"] < 400
        assert r["sim_time"] > 0 and r["cells_per_pair"] > 0
        assert abs(r["W"] - (r["N"] / 225 if r["N"] == 900 else 1.6)) < 1e-12
    assert "pair collisions/s/core" in out and "B/particle" in out


def test_bench_particles_replay_continues_the_warm_case(tmp_path, capsys):
    bench_particles.main(["--save-warm", str(tmp_path), "--warmup", "3000", "--large-N", "900"])
    bench_particles.main(["--replay", str(tmp_path / "warm360.npz"), "--collisions", "2000"])
    out = capsys.readouterr().out
    twin = bench_particles.warm_case(360, 1.6, warmup=3000)
    twin.run(collisions=2000, progress=False)
    assert f"to t = {twin.t!r}" in out  # the replay is the same trajectory
