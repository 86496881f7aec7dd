"""The cache's storage of stage values as data (``analysis.codec``): every registered type
comes back exactly, an unregistered one is refused naming the stage, and an entry that
fails any check (or carries a pickle) is refused without running anything."""

from collections import namedtuple
from fractions import Fraction
import io
import json
import math
import pickle

from hypothesis import given, strategies as st
import numpy as np
import pandas as pd
import pytest

from analysis import codec
from analysis.pictures import Box
from tests.hostile import HOSTILE, Planted, hostile_values


def same(a, b, where="value"):
    """Exact equality, type by type (a float and a numpy float64 differ, so do a list
    and a tuple, a str and an object column); NaN equals NaN."""
    assert type(a) is type(b), (where, type(a), type(b))
    if isinstance(a, pd.DataFrame):
        pd.testing.assert_frame_equal(a, b, check_exact=True, check_index_type=True, check_column_type=True)
        assert list(a.dtypes) == list(b.dtypes) and a.columns.dtype == b.columns.dtype, where
        assert type(a.index) is type(b.index) and a.index.name == b.index.name, where
        same(a.attrs, b.attrs, f"{where}.attrs")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), where
    elif isinstance(a, dict):
        assert len(a) == len(b), where
        for (ka, va), (kb, vb) in zip(a.items(), b.items()):
            same(ka, kb, f"{where} key {ka!r}")
            same(va, vb, f"{where}[{ka!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), where
    else:
        assert a == b, (where, a, b)
        if isinstance(a, float):
            assert math.copysign(1.0, a) == math.copysign(1.0, b), where  # -0.0 stays -0.0


def _tables():
    rows = pd.DataFrame([dict(h=0.5, method="ssa", n=3, ok=True), dict(h=0.7, method="langevin", n=4, ok=False)])
    mixed = pd.concat([rows, pd.DataFrame([dict(method="sdeint", note="walls")])], ignore_index=True)
    obj = pd.DataFrame({"mu": pd.Series([6.5, None, 7.25], dtype=object), "K": [3, 4, 5]})
    picked = rows.set_index("method")  # a named text index
    sparse = pd.DataFrame({"N_side": [3, 7, 9], "F": [0.1, 0.2, np.nan]}, index=[4, 17, 2])
    profile = pd.DataFrame({"z": np.linspace(0, 1, 5), "n": np.arange(5.0)})
    profile.attrs = {"info": {"seed": {"entropy": 2 ** 100 + 1, "spawn_key": [0, 3]}}, "time": np.float64(100.0)}
    numbered = pd.DataFrame(np.arange(6.0).reshape(2, 3))  # RangeIndex columns
    return [rows, mixed, obj, picked, sparse, profile, numbered, pd.DataFrame(), pd.DataFrame(columns=["a", "b"]),
            pd.DataFrame({"x": [1, 2]}, index=pd.RangeIndex(10, 14, 2, name="k"))]


def _value():
    scalars = [t(1) for t in (np.bool_, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32,
                              np.uint64, np.float16, np.float32, np.float64)]
    arrays = [np.arange(6, dtype=np.int32).reshape(2, 3), np.asfortranarray(np.random.default_rng(1).random((3, 4))),
              np.array([True, False]), np.array(2.5), np.array(["a", "bc"]), np.array([1 + 2j]),
              np.array([np.nan, np.inf, -np.inf, -0.0]), np.empty((0, 3)), np.array([b"x"]), np.uint64([2 ** 64 - 1])]
    return {"table": _tables(), "scalars": scalars + [np.float64(np.nan), np.str_("left")],
            "arrays": arrays, "floats": [0.1, -0.0, math.nan, math.inf, -math.inf, 1e-310, 1e308],
            "ints": [0, -1, 2 ** 128, True, False], "text": ["", "ü \"quoted\" \\ \n", None],
            "by height": {0.6: (np.arange(3.0), np.ones(3)), 1.0: None},
            "residences": {(10, 5.0, "gillespie"): np.arange(4.0)}, 7: [(), [], {}],
            "box": Box(1.6, 0.01, 0.9, 0.1, True, 2.0), "nested": [[{"frames": [{"t": 1.0, "x": np.zeros(2)}]}]]}


def _through_a_file(members):
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **members)
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def test_every_registered_type_comes_back_exactly():
    value = _value()
    same(value, codec.decode(_through_a_file(codec.encode(value, "stage t", "k1")), "stage t", "k1"))


@HOSTILE
@given(st.lists(hostile_values().filter(lambda v: type(v) is not object), max_size=4),
       st.dictionaries(st.one_of(st.floats(allow_nan=False), st.text(max_size=3), st.integers()), hostile_values()
                       .filter(lambda v: type(v) is not object), max_size=3))
def test_any_hostile_value_comes_back_exactly(items, by_key):
    """The values of the hostile-input contract (NaN, infinities, -0.0, huge ints, odd
    text, numpy scalars and arrays) in lists, tuples and dicts keyed by any of them."""
    value = {"items": items, "tuple": tuple(items), "by key": by_key}
    same(value, codec.decode(_through_a_file(codec.encode(value, "stage t", "k")), "stage t", "k"))


def test_an_entry_file_round_trips_and_is_written_atomically(tmp_path):
    path = tmp_path / "stages" / "t-k1.npz"
    codec.write(path, _value(), "stage t", "k1")
    same(_value(), codec.read(path, "stage t", "k1"))
    assert [p.name for p in path.parent.iterdir()] == ["t-k1.npz"]  # no temporary file left


Point = namedtuple("Point", "x y")


@pytest.mark.parametrize("bad,where,kind", [
    ({"a": {1, 2}}, r"value\['a'\]", "set"),
    ({"a": [np.array([object()])]}, r"value\['a'\]\[0\]", "dtype object"),
    ({"s": pd.Series([1.0])}, r"value\['s'\]", "Series"),
    ({"p": Point(1, 2)}, r"value\['p'\]", "Point"),
    ([Fraction(1, 3)], r"value\[0\]", "fractions.Fraction"),
    ({"t": pd.DataFrame({"c": pd.Categorical(["a"])})}, r"value\['t'\]\['c'\]", "Categorical"),
    ({"t": pd.DataFrame({"c": [1]}, index=pd.MultiIndex.from_tuples([(1, 2)]))}, r"value\['t'\].index", "MultiIndex"),
])
def test_a_type_without_a_codec_is_refused_naming_the_stage_and_where(tmp_path, bad, where, kind):
    with pytest.raises(TypeError, match=rf"stage hopping: {where} .*{kind}"):
        codec.write(tmp_path / "hopping-k.npz", bad, "stage hopping", "k")
    assert not list(tmp_path.iterdir())  # refused before any file is made


def _entry(value=None):
    return codec.encode({"eps": np.arange(4.0), "N": 3} if value is None else value, "stage t", "k")


def _redigest(members):
    arrays = {k: v for k, v in members.items() if k not in ("manifest", "digest")}
    return dict(members, digest=codec.digest(members["manifest"].tobytes(), arrays))


def _with_manifest(members, edit):
    """The entry with its manifest edited and its digest made valid again: what a writer
    who knows the format could place."""
    head = json.loads(members["manifest"].tobytes())
    edit(head)
    text = json.dumps(head).encode()
    return _redigest(dict(members, manifest=np.frombuffer(text, dtype=np.uint8)))


def _set(path, value):
    def edit(head):
        node = head
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return edit


@pytest.mark.parametrize("tamper,match", [
    (lambda m: dict(m, a0=m["a0"][::-1].copy()), "digest"),                       # content altered
    (lambda m: _redigest(dict(m, a0=m["a0"][:3])), "shape"),                       # shape changed, digest redone
    (lambda m: _redigest(dict(m, a0=m["a0"].astype(np.float32))), "dtype"),
    (lambda m: _redigest(dict(m, a1=np.zeros(2))), "belong to no value"),          # an extra member
    (lambda m: _redigest({k: v for k, v in m.items() if k != "a0"}), "missing"),
    (lambda m: {k: v for k, v in m.items() if k != "manifest"}, "no manifest"),
    (lambda m: _with_manifest(m, _set(["key"], "other")), "expected"),             # stored under another key
    (lambda m: _with_manifest(m, _set(["what"], "stage other")), "expected"),
    (lambda m: _with_manifest(m, _set(["value", "t"], "builtins.eval")), "unknown tag"),
    (lambda m: _with_manifest(m, _set(["value", "v", 0, 1, "v", "shape"], [5])), "declares"),
    (lambda m: _with_manifest(m, _set(["value", "v"], {"eps": 1})), "expected a list"),
])
def test_an_entry_failing_a_check_is_refused(tamper, match):
    with pytest.raises(codec.EntryError, match=match):
        codec.decode(tamper(_through_a_file(_entry())), "stage t", "k")


def test_a_dataclass_entry_with_other_fields_is_refused():
    members = codec.encode(Box(1.6, 0.01, 0.9, 0.1, True, 2.0), "stage t", "k")
    bad = _with_manifest(members, lambda head: head["value"]["v"].pop("z_top"))
    with pytest.raises(codec.EntryError, match="fields"):
        codec.decode(bad, "stage t", "k")


@pytest.mark.parametrize("form", ["pickle", "object member", "pickled manifest"])
def test_a_planted_pickle_is_never_run(tmp_path, form):
    marker = tmp_path / "ran"
    path = tmp_path / "t-k.npz"
    if form == "pickle":
        path.write_bytes(pickle.dumps(Planted(marker)))
    else:
        members = _through_a_file(_entry())
        planted = np.array([Planted(marker)], dtype=object)
        members = dict(members, **({"a0": planted} if form == "object member" else {"manifest": planted}))
        with open(path, "wb") as fh:
            np.savez(fh, allow_pickle=True, **members)
    with pytest.raises(ValueError):
        codec.read(path, "stage t", "k")
    assert not marker.exists()
