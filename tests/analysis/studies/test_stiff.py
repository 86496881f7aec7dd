"""The stiff scene: no cell may be a silent wrong answer."""

import pandas as pd
import pytest

from analysis.studies.stiff import run_cell


@pytest.fixture(scope="module")
def table(quick_scene):
    return pd.read_csv(quick_scene("stiff") / "stiff.csv", keep_default_na=False, na_values=[""])


def test_every_cell_has_its_expected_status(table):
    assert set(table.status) <= {"accurate", "refused"}, table[table.status == "WRONG"]
    wrong = table[table.status != table.expected]
    assert wrong.empty, wrong[["case", "status", "expected", "message"]]
    ref = table[table.status == "refused"]
    assert ref.message.str.match(r"^(ValueError|FloatingPointError|ProfileError): \S").all()


def test_the_table_covers_every_component_and_both_outcomes(table):
    assert {"profile solver", "flux table", "bifurcation", "exact formulas", "Gillespie",
            "Langevin", "disc simulation"} <= set(table.component)
    assert {"accurate", "refused"} == set(table.status)
    assert {"accurate", "refused"} == set(table.expected)


def test_a_wrong_answer_or_an_unexpected_error_is_not_hidden():
    assert run_cell("c", "x", lambda rng: (1.0, 0.5, "ref"), None)["status"] == "WRONG"
    assert run_cell("c", "x", lambda rng: (0.4, 0.5, "ref"), None)["status"] == "accurate"
    assert run_cell("c", "x", lambda rng: (float("nan"), 0.5, "ref"), None)["status"] == "WRONG"
    row = run_cell("c", "x", lambda rng: (_ for _ in ()).throw(FloatingPointError("overflow")), None)
    assert row["status"] == "refused" and row["message"] == "FloatingPointError: overflow"
    with pytest.raises(ZeroDivisionError):  # not a refusal: a bug, and it propagates
        run_cell("c", "x", lambda rng: 1 / 0, None)


@pytest.mark.parametrize("case,error", [
    ("dt = 10 relaxation times (EM)", "ValueError: dt = "),
    ("N = 1e6, mu = 20, default drift table", "ValueError: n_grid = 16384 is too coarse"),
    ("N = 200, mu = 20 (EM, dt = 0.02 tau at the well, far beyond the stiff middle)",
     "FloatingPointError: a path left [-1/2, 1/2]"),
    ("N = 1e4, mu = 20: MFPT overflows double", "FloatingPointError: mfpt = exp("),
    ("N = 1e6, t_end beyond double range", "ValueError: t_end * R_max"),
    ("e = 0.95, N = 1e6 (dense)", "ProfileError: "),
    ("slit at the floor, h = S/2", "ValueError: h must be > S/2 + r"),
])
def test_hopeless_inputs_are_refused_with_their_reason(table, case, error):
    row = table.set_index("case").loc[case]
    assert row.status == "refused" and row.message.startswith(error)
