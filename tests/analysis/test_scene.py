"""Scene files under hostile input: any value for any key of any section is either
accepted (and then of the declared type and range) or refused with a ValueError naming
``section.key``, before any work."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from analysis import run  # noqa: F401  (registers every section)
from analysis.scene import SCHEMA, validate
from analysis.stages import OUTPUTS

from ..hostile import HOSTILE

# what TOML can hold: numbers (nan and inf included), strings, booleans, lists, tables
TOML_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**19), 10**19), st.text(max_size=6),
    st.booleans(), st.lists(st.one_of(st.floats(allow_nan=True), st.integers(-10, 10**6), st.text(max_size=3)),
                            max_size=4),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
KEYS = [(sec, key) for sec, body in SCHEMA.items() for key in body.fields]


def _scene(section, key, value):
    return {"name": "hostile", "outputs": ["bifurcation_simplified"], section: {key: value}}


@pytest.mark.parametrize("section,key", KEYS)
@HOSTILE
@given(value=TOML_VALUES)
def test_any_value_of_any_key_is_accepted_or_refused_by_name(section, key, value):
    try:
        sc = validate(_scene(section, key, value), outputs_known=OUTPUTS)
    except ValueError as err:
        assert f"{section}.{key}" in str(err) or f"[{section}]" in str(err), str(err)
        return
    clean = sc["settings"][section][key]
    field = SCHEMA[section].fields[key]
    if field.kind == "float":
        assert isinstance(clean, float) and math.isfinite(clean)
    if field.kind in ("int", "float"):
        assert field.lo is None or clean >= field.lo
        assert field.hi is None or clean <= field.hi


@pytest.mark.parametrize("text,needle", [
    ('name = "x"\noutputs = ["hopping"]\n[hopping]\nN = 1e400\n', "hopping.N"),
    ('name = "x"\noutputs = ["hopping"]\n[hopping]\nt_end = nan\n', "hopping.t_end"),
    ('name = "x"\noutputs = ["fig3"]\n[discs]\nhs = []\n', "discs.hs"),
    ('name = "x"\noutputs = ["fig3"]\n[discs]\nhs = [0.9, -1.0]\n', "discs.hs[1]"),
    ('name = "x"\noutputs = ["variance"]\n[variance]\nmu_min = 7.0\nmu_max = 5.0\n', "mu_max must exceed mu_min"),
    ('name = "x"\noutputs = ["hopping"]\n[quick.hopping]\nN = 1\n', "quick.hopping.N"),
])
def test_listed_bad_scenes_name_the_key(tmp_path, text, needle):
    from analysis.run import load_scene
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        load_scene(p)
