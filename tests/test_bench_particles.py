"""The particle benchmark runs end to end on a small budget (its rates are not tested:
speed lives in the benchmark, not in the suite)."""

import math

from analysis import bench_particles


def test_bench_particles_small(capsys):
    rows = bench_particles.main(["--collisions", "5000", "--warmup", "2000",
                                 "--large-N", "900"])
    out = capsys.readouterr().out
    assert [r["N"] for r in rows] == [360, 900]
    for r in rows:
        assert math.isfinite(r["pairs_per_s"]) and r["pairs_per_s"] > 0
        # about 20 per-disc arrays of 8 bytes plus the tree, cell heads and histograms
        assert 160 < r["bytes_per_particle"] < 400
        assert r["sim_time"] > 0 and r["cells_per_pair"] > 0
        assert abs(r["W"] - (1.6 if r["N"] == 360 else r["N"] / 225)) < 1e-12
    assert "pair collisions/s/core" in out and "B/particle" in out
