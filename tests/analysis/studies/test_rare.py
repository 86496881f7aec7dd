"""The rare-switching scene (quick variant) and the rare benchmark run end to end and
their splitting estimates sit within a few reported errors of the exact values."""

import numpy as np
import pandas as pd

from analysis import bench_rare
from analysis import run as run_mod


def test_quick_rare_switching_scene(tmp_path):
    rec = run_mod.run_scene("rare-switching", tmp_path / "out", quick=True, cache=tmp_path / "c", max_workers=1,
                            progress=False)
    assert sorted(rec.ran) == ["memory_switching", "rare_error_vs_time", "rare_mfpt", "rare_particles"]
    for name in ("rare_mfpt.csv", "rare_error_vs_time.csv", "rare_switching.png", "rare_switching.pdf", "report.md"):
        assert (tmp_path / "out" / name).exists(), name
    tab = pd.read_csv(tmp_path / "out" / "rare_mfpt.csv")
    assert set(tab.dynamics) == {"chain", "langevin"} and set(tab.model) == {"simplified", "hydro"}
    assert np.all(np.abs(tab.z) < 4.0)
    assert "Disabled" in (tmp_path / "out" / "report.md").read_text()  # no disc run in the quick variant
    assert "memory_switching.enabled = false" in (tmp_path / "out" / "report.md").read_text()
    assert not (tmp_path / "out" / "memory_switching.csv").exists()


def test_bench_rare_quick(capsys):
    rows = bench_rare.main(["--quick", "--rel-error", "0.2"])
    assert [r["target"] for r in rows] == ["1e6", "1e12"]
    for r in rows:
        assert abs(r["log10_exact"] - int(r["target"][2:])) < 0.5
        assert r["rel_se"] <= 0.2 and abs(r["z"]) < 4.0
    assert "brute-force" in capsys.readouterr().out
