"""The command line: the default scene end to end, and one clear line (exit code 2) for
every usage error."""

import importlib
from itertools import chain
from pathlib import Path

import pandas as pd
import pytest

from analysis.cli import BENCHES, main


def test_default_scene_writes_tables_figures_and_report(tmp_path):
    assert main(["run", "--quick", "--out", str(tmp_path), "--workers", "1"]) == 0
    for name in ("profiles.csv", "bifurcation.csv", "critical.csv", "report.md",
                 "fig2_profiles.png", "fig2_profiles.pdf", "fig3_bifurcation.png", "fig3_bifurcation.pdf",
                 "hopping_eps.csv", "hopping_histogram.csv", "hopping.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert not (tmp_path / "INCOMPLETE").exists()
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
    # the report lists the settings the results depend on, defaults included
    assert "`bifurcation.n_grid` = 200" in report and "`hopping.dt_sample` = 20.0" in report


def _one_line_error(capsys, argv, *needles):
    with pytest.raises(SystemExit) as info:
        code = main(argv)
        raise SystemExit(code)
    err = capsys.readouterr().err.strip()
    assert info.value.code == 2, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("sanddemon run: "), err
    for needle in needles:
        assert needle in err, err
    return err


SCENE = """
name = "t-cli"
outputs = ["bifurcation_simplified"]
[bifurcation]
N = 200
n_h = 4
"""


def test_usage_errors_are_one_line_with_exit_code_2(tmp_path, capsys):
    good = tmp_path / "good.toml"
    good.write_text(SCENE)
    _one_line_error(capsys, ["run", "nosuchscene", "--out", str(tmp_path / "o")], "unknown scene")
    _one_line_error(capsys, ["run", str(tmp_path / "missing.toml")], "missing.toml", "does not exist")
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    _one_line_error(capsys, ["run", str(good), "--out", str(a_file)], "out:", "not a folder")
    _one_line_error(capsys, ["run", str(good), "--out", "/proc/sanddemon-out"], "out:", "cannot write")
    latin = tmp_path / "latin.toml"
    latin.write_bytes(SCENE.replace("t-cli", "t-cli-\xe9").encode("latin-1"))
    _one_line_error(capsys, ["run", str(latin)], "latin.toml", "not UTF-8")
    heights = tmp_path / "heights.toml"
    heights.write_text(SCENE + "h_min = 1.0\nh_max = 0.5\n")
    _one_line_error(capsys, ["run", str(heights), "--out", str(tmp_path / "o")], "h_min", "h_max")
    _one_line_error(capsys, ["run", str(good), "--workers", "0"], "--workers", ">= 1")
    escape = tmp_path / "escape.toml"
    escape.write_text(SCENE.replace('"t-cli"', '"../../outside"'))
    _one_line_error(capsys, ["run", str(escape)], "name")
    assert not (tmp_path.parent / "outside").exists()


def test_unknown_scene_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("analysis.run.run_stages", lambda *a, **k: pytest.fail("work started"))
    _one_line_error(capsys, ["run", "nosuchscene", "--out", str(tmp_path)], "unknown scene")


def test_scenes_lists_the_builtins(capsys):
    assert main(["scenes"]) == 0
    assert "default" in capsys.readouterr().out


# -- every subcommand parses its arguments: --help does no work, a bad flag exits 2 -------

# what each command would start with: replaced by a failure while --help and bad flags run
WORK = {"run": ["analysis.run.run_scene", "analysis.run.load_scene"],
        "movie": ["analysis.run.run_scene", "analysis.run.load_scene"],
        "scenes": ["analysis.run.load_scene"],
        "hydro": ["analysis.bench_hydro.solve_profile"],
        "particles": ["analysis.bench_particles.compile_time", "analysis.bench_particles.bench_case"],
        "rare": ["analysis.bench_rare.run_case"], "rates": ["analysis.bench_rates.granular"],
        "stochastic": ["analysis.bench_stochastic.throughput"]}
COMMANDS = [[], ["run"], ["movie"], ["scenes"], ["bench"]] + [["bench", b] for b in sorted(BENCHES)]


def _no_work(monkeypatch):
    assert set(BENCHES) <= set(WORK), "a new benchmark needs its entry in WORK"
    for target in set(chain(*WORK.values())):
        importlib.import_module(target.rpartition(".")[0])
        monkeypatch.setattr(target, lambda *a, target=target, **k: pytest.fail(f"{target} ran"))


def _exit_code(argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    return info.value.code


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "sanddemon")
def test_help_prints_the_usage_and_does_nothing_else(command, capsys, monkeypatch):
    _no_work(monkeypatch)
    assert _exit_code(command + ["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: " + " ".join(["sanddemon"] + command)), out


@pytest.mark.parametrize("command", [c for c in COMMANDS if c and c != ["bench"]], ids=" ".join)
def test_an_unknown_flag_is_one_line_with_exit_code_2(command, capsys, monkeypatch):
    _no_work(monkeypatch)
    assert _exit_code(command + ["--no-such-flag"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--no-such-flag" in err, err
    # the subcommand that refused it says who it is
    assert err.startswith(" ".join(["sanddemon"] + command) + ": "), err


@pytest.mark.parametrize("argv, needle", [(["bench", "nosuch"], "invalid choice"),
                                          (["bench", "rare", "--rel-error", "2"], "--rel-error"),
                                          (["bench", "particles", "--collisions", "0"], "--collisions"),
                                          (["bench", "hydro", "extra"], "unrecognized arguments"),
                                          (["run", "--workers", "two"], "--workers")])
def test_a_malformed_value_is_one_line_with_exit_code_2(argv, needle, capsys, monkeypatch):
    _no_work(monkeypatch)
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


# -- the movie of a scene without disc runs is refused -------------------------------------

def test_the_movie_of_a_scene_without_discs_is_refused_in_at_most_three_lines(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("analysis.run.run_stages", lambda *a, **k: pytest.fail("work started"))
    scene = tmp_path / "nodiscs.toml"
    scene.write_text(SCENE)
    for name in ("default", str(scene)):
        assert main(["movie", name, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert 1 <= len(err.strip().splitlines()) <= 3 and "Traceback" not in err, err
        assert err.startswith("sanddemon movie: ") and "[discs]" in err, err
        # it points to the built-in scenes that do have disc runs, and those really do
        assert "fig4" in err
    assert not (tmp_path / "o").exists()
    assert main(["movie", "nosuchscene"]) == 2
    assert "unknown scene" in capsys.readouterr().err


def test_the_scenes_a_movie_can_film_are_those_with_disc_runs():
    from analysis.cli import disc_scenes
    from analysis.run import load_scene
    from analysis.scene import builtin_names
    names = disc_scenes()
    assert "fig4" in names and "default" not in names
    for name in builtin_names():  # against the TOML files themselves
        text = (Path(__file__).parents[2] / "analysis" / "scenes" / f"{name}.toml").read_text()
        assert (name in names) == ("\n[discs]" in text), name
        assert load_scene(name)["name"] == name
