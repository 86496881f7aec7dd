import pandas as pd
import pytest

from analysis.cli import main


def test_default_scene_writes_tables_figures_and_report(tmp_path):
    assert main(["run", "--quick", "--out", str(tmp_path), "--workers", "1"]) == 0
    for name in ("profiles.csv", "bifurcation.csv", "critical.csv", "report.md",
                 "fig2_profiles.png", "fig2_profiles.pdf", "fig3_bifurcation.png", "fig3_bifurcation.pdf",
                 "hopping_eps.csv", "hopping_histogram.csv", "hopping.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    prof = pd.read_csv(tmp_path / "profiles.csv")
    assert {"z", "n_full", "T_full", "n_const", "T_const"} <= set(prof.columns)
    diag = pd.read_csv(tmp_path / "bifurcation.csv")
    assert set(diag.theory) == {"full", "simplified"}
    assert diag.residual.max() < 1e-9
    crit = pd.read_csv(tmp_path / "critical.csv").set_index("theory")
    assert crit.loc["simplified", "mu_c"] == pytest.approx(4.0, rel=1e-10)
    # the full theory's symmetric state loses stability between the tabulated heights
    sym = diag[(diag.theory == "full") & (diag.branch == "symmetric")]
    assert sym[sym.h < crit.loc["full", "h_c"]].stable.all()
    assert not sym[sym.h > crit.loc["full", "h_c"]].stable.any()
    # the hopping run samples the exact stationary law of its chain (folded on |eps|)
    hist = pd.read_csv(tmp_path / "hopping_histogram.csv")
    assert hist.exact.sum() == pytest.approx(1.0, rel=1e-12) and hist.empirical.sum() == pytest.approx(1.0)
    mean_emp, mean_ex = (hist.abs_eps * hist.empirical).sum(), (hist.abs_eps * hist.exact).sum()
    assert mean_emp == pytest.approx(mean_ex, abs=0.01)
    report = (tmp_path / "report.md").read_text()
    assert "Critical heights" in report and "numpy" in report


def test_unknown_scene_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="unknown scene"):
        main(["run", "nosuchscene", "--out", str(tmp_path)])


def test_scenes_lists_the_builtins(capsys):
    main(["scenes"])
    assert "default" in capsys.readouterr().out
