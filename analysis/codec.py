"""How the cache stores stage values and task results: as data, never as code.

An entry is one ``.npz`` archive, read with ``allow_pickle=False``. Its member
``manifest`` is JSON (UTF-8 bytes) describing the value as a tree: JSON's own strings,
ints, floats, booleans and null, and nodes ``{"t": tag, "v": body}`` of registered
types, whose bodies point at the other members (``a0``, ``a1``, ...) by name with their
dtype and shape. The member ``digest`` is the SHA-256 of the manifest and of every array
(name, dtype, shape, bytes). Nothing in an entry names a function or a class to call: a
decoder is found by its tag in this module's registry, so an entry can at worst hold
wrong numbers, never run code. (A pickle runs whatever it names while it loads, and
anyone who can write to a cache folder, shared on a cluster or copied from a colleague,
could have placed one.)

Each type a stored value may hold has an encoder and a decoder, registered by
:func:`register` as scipy registers its methods: lists, tuples, dicts (any keys that are
themselves encodable), numpy arrays (numbers, booleans, text; never objects) and numpy
scalars, pandas DataFrames with a ``RangeIndex`` or a plain ``Index`` (numeric columns as
arrays, text and object columns as JSON lists; index, column labels and ``attrs`` kept),
and dataclasses registered with :func:`register_dataclass` (their fields by name). A
value holding any other type is refused when stored, with a :class:`TypeError` naming
the stage and where in the value the type sits, so a new stage declares its format.

Reading checks an entry before use (:func:`read`): the archive's members, the digest,
the manifest's format, stage and key, every node's tag and body, every array's dtype and
shape against what the manifest declares, each array used exactly once, a dataclass's
fields. An entry failing any check raises :class:`EntryError`; the cache deletes and
recomputes it.
"""

from dataclasses import dataclass
import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path
import tempfile

import numpy as np
import pandas as pd

FORMAT = "sanddemon-entry-v1"
# dtype kinds an array may have: booleans, integers, floats, complex, text (never "O")
ARRAY_KINDS = "biufcUS"
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class EntryError(ValueError):
    """A cache entry failed a check on reading: it is not used."""


@dataclass(frozen=True)
class Codec:
    """How one type is stored: ``encode(value, writer, where) -> body`` (JSON data, the
    arrays handed to ``writer.array``) and ``decode(body, reader) -> value``."""

    tag: str
    type: type
    encode: object
    decode: object


CODECS = {}   # type -> Codec
_BY_TAG = {}  # tag -> Codec


def register(cls, tag, encode, decode):
    """Register how values of exactly type ``cls`` (not its subclasses) are stored under
    ``tag``. Returns the :class:`Codec`."""
    if tag in _BY_TAG and _BY_TAG[tag].type is not cls:
        raise ValueError(f"tag: {tag!r} is already the tag of {_BY_TAG[tag].type!r}")
    codec = Codec(tag, cls, encode, decode)
    CODECS[cls] = _BY_TAG[tag] = codec
    return codec


def register_dataclass(cls):
    """Register a dataclass, stored as its fields by name (each an encodable value);
    usable as a class decorator. Reading checks that the fields are exactly the class's."""
    names = [f.name for f in dataclasses.fields(cls)]
    if not all(f.init for f in dataclasses.fields(cls)):
        raise ValueError(f"cls: {cls.__qualname__} has fields outside __init__; register its own codec")

    def encode(value, w, where):
        return {n: w.node(getattr(value, n), f"{where}.{n}") for n in names}

    def decode(body, r):
        if type(body) is not dict or sorted(body) != sorted(names):
            raise EntryError(f"{cls.__qualname__}: fields {sorted(body) if type(body) is dict else body!r}, "
                             f"expected {sorted(names)}")
        return cls(**{n: r.node(body[n]) for n in names})

    register(cls, f"{cls.__module__}.{cls.__qualname__}", encode, decode)
    return cls


def _name(t):
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


class Writer:
    """Turns a value into manifest nodes, collecting its arrays."""

    def __init__(self, what):
        self.what, self.arrays = what, {}

    def node(self, value, where="value"):
        t = type(value)
        if value is None or t in (bool, str, int):
            return value
        if t is float:
            return value if math.isfinite(value) else {"t": "float", "v": repr(value)}
        codec = CODECS.get(t)
        if codec is None:
            raise TypeError(f"{self.what}: {where} is a {_name(t)}, which the cache cannot store (no codec in "
                            "analysis.codec): register one (codec.register, codec.register_dataclass) or return "
                            "plain data")
        return {"t": codec.tag, "v": codec.encode(value, self, where)}

    def array(self, a, where):
        if a.dtype.kind not in ARRAY_KINDS:
            raise TypeError(f"{self.what}: {where} is an array of dtype {a.dtype}, which the cache cannot store "
                            f"(kinds {ARRAY_KINDS!r} only)")
        name = f"a{len(self.arrays)}"
        self.arrays[name] = a
        return {"array": name, "dtype": a.dtype.str, "shape": list(a.shape)}


class Reader:
    """Turns manifest nodes back into a value, checking each against the arrays."""

    def __init__(self, arrays):
        self.arrays, self.used = arrays, set()

    def node(self, n):
        if n is None or type(n) in (bool, str, int, float):
            return n
        if type(n) is not dict or set(n) != {"t", "v"}:
            raise EntryError(f"malformed node {str(n)[:80]!r}")
        if n["t"] == "float":
            if n["v"] not in _NONFINITE:
                raise EntryError(f"bad float {n['v']!r}")
            return _NONFINITE[n["v"]]
        codec = _BY_TAG.get(n["t"])
        if codec is None:
            raise EntryError(f"unknown tag {n['t']!r}")
        return codec.decode(n["v"], self)

    def array(self, ref):
        if type(ref) is not dict or set(ref) != {"array", "dtype", "shape"}:
            raise EntryError(f"malformed array reference {str(ref)[:80]!r}")
        name = ref["array"]
        if type(name) is not str or name not in self.arrays or name in self.used:
            raise EntryError(f"array {name!r} missing or used twice")
        a = self.arrays[name]
        if a.dtype.str != ref["dtype"] or list(a.shape) != ref["shape"]:
            raise EntryError(f"array {name}: dtype {a.dtype.str}, shape {list(a.shape)}; the manifest declares "
                             f"{ref['dtype']}, {ref['shape']}")
        self.used.add(name)
        return a


def _list(n):
    if type(n) is not list:
        raise EntryError(f"expected a list, got {str(n)[:80]!r}")
    return n


def _decode_dict(body, r):
    out = {}
    for pair in _list(body):
        if type(pair) is not list or len(pair) != 2:
            raise EntryError(f"malformed dict item {str(pair)[:80]!r}")
        try:
            out[r.node(pair[0])] = r.node(pair[1])
        except TypeError:
            raise EntryError(f"unhashable dict key {str(pair[0])[:80]!r}") from None
    return out


register(list, "list", lambda v, w, where: [w.node(x, f"{where}[{i}]") for i, x in enumerate(v)],
         lambda body, r: [r.node(x) for x in _list(body)])
register(tuple, "tuple", lambda v, w, where: [w.node(x, f"{where}[{i}]") for i, x in enumerate(v)],
         lambda body, r: tuple(r.node(x) for x in _list(body)))
register(dict, "dict", lambda v, w, where: [[w.node(k, f"{where} key {k!r}"), w.node(x, f"{where}[{k!r}]")]
                                            for k, x in v.items()], _decode_dict)
register(np.ndarray, "ndarray", lambda v, w, where: w.array(v, where), lambda body, r: r.array(body))


# -- numpy scalars: their dtype and their value as a Python number ------------------------

_SCALARS = (np.bool_, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64,
            np.float16, np.float32, np.float64, np.str_)


def _decode_scalar(body, r):
    if type(body) is not dict or set(body) != {"dtype", "value"} or type(body["dtype"]) is not str:
        raise EntryError(f"malformed numpy scalar {str(body)[:80]!r}")
    try:
        dt = np.dtype(body["dtype"])
    except TypeError:
        raise EntryError(f"bad dtype {body['dtype']!r}") from None
    if dt.type not in _SCALARS:
        raise EntryError(f"numpy scalar of dtype {dt} is not storable")
    return dt.type(r.node(body["value"]))


for _t in _SCALARS:
    register(_t, f"numpy.{_t.__name__}", lambda v, w, where: {"dtype": v.dtype.str, "value": w.node(v.item(), where)},
             _decode_scalar)
del _t


# -- pandas tables ------------------------------------------------------------------------
# A column (or an index's values) is numeric (an array), text (pandas' str dtype) or
# object (a JSON list of encodable values, e.g. floats and None).

def _encode_values(values, w, where):
    dt = values.dtype
    if isinstance(dt, np.dtype) and dt.kind in ARRAY_KINDS:
        return {"kind": "numpy", "array": w.array(values.to_numpy(), where)}
    if isinstance(dt, pd.StringDtype) and dt.na_value is not pd.NA:  # the default str dtype (NaN for missing)
        return {"kind": "str", "storage": dt.storage,
                "values": [w.node(x, f"{where}[{i}]") for i, x in enumerate(values.to_numpy(dtype=object))]}
    if dt == np.dtype(object):
        return {"kind": "object", "values": [w.node(x, f"{where}[{i}]") for i, x in enumerate(values.to_numpy())]}
    raise TypeError(f"{w.what}: {where} has dtype {dt!r}, which the cache cannot store")


def _decode_values(body, r):
    """(values, dtype) of a column or an index."""
    if type(body) is not dict or "kind" not in body:
        raise EntryError(f"malformed column {str(body)[:80]!r}")
    kind = body["kind"]
    if kind == "numpy" and set(body) == {"kind", "array"}:
        a = r.array(body["array"])
        return a, a.dtype
    if kind == "str" and set(body) == {"kind", "storage", "values"} and body["storage"] in ("python", "pyarrow"):
        try:
            dt = pd.StringDtype(body["storage"], na_value=np.nan)
            return pd.array([r.node(x) for x in _list(body["values"])], dtype=dt), dt
        except (ImportError, TypeError, ValueError) as err:  # pyarrow absent, a value not text
            raise EntryError(f"text column: {err}") from None
    if kind == "object" and set(body) == {"kind", "values"}:
        items = [r.node(x) for x in _list(body["values"])]
        a = np.empty(len(items), dtype=object)
        for i, x in enumerate(items):  # one by one: a list item must not become a dimension
            a[i] = x
        return a, a.dtype
    raise EntryError(f"malformed column {str(body)[:80]!r}")


def _encode_index(idx, w, where):
    if type(idx) is pd.RangeIndex:
        return {"range": [idx.start, idx.stop, idx.step], "name": w.node(idx.name, f"{where}.name")}
    if type(idx) is pd.Index:
        return {"values": _encode_values(idx, w, where), "name": w.node(idx.name, f"{where}.name")}
    raise TypeError(f"{w.what}: {where} is a {_name(type(idx))}, which the cache cannot store (a RangeIndex or "
                    "an Index only)")


def _decode_index(body, r):
    if type(body) is dict and set(body) == {"range", "name"}:
        lo, hi, step = body["range"] if type(body["range"]) is list and len(body["range"]) == 3 else (None,) * 3
        if not all(type(x) is int for x in (lo, hi, step)) or step == 0:
            raise EntryError(f"malformed range {body['range']!r}")
        return pd.RangeIndex(lo, hi, step, name=r.node(body["name"]))
    if type(body) is dict and set(body) == {"values", "name"}:
        values, dt = _decode_values(body["values"], r)
        return pd.Index(values, dtype=dt, name=r.node(body["name"]))
    raise EntryError(f"malformed index {str(body)[:80]!r}")


def _encode_frame(df, w, where):
    return {"index": _encode_index(df.index, w, f"{where}.index"),
            "columns": _encode_index(df.columns, w, f"{where}.columns"),
            "data": [_encode_values(df.iloc[:, i], w, f"{where}[{df.columns[i]!r}]") for i in range(df.shape[1])],
            "attrs": w.node(dict(df.attrs), f"{where}.attrs")}


def _decode_frame(body, r):
    if type(body) is not dict or set(body) != {"index", "columns", "data", "attrs"}:
        raise EntryError(f"malformed table {str(body)[:80]!r}")
    index, columns = _decode_index(body["index"], r), _decode_index(body["columns"], r)
    data = [_decode_values(c, r) for c in _list(body["data"])]
    if len(data) != len(columns) or any(len(v) != len(index) for v, _ in data):
        raise EntryError(f"table of {len(columns)} columns and {len(index)} rows holds columns of lengths "
                         f"{[len(v) for v, _ in data]}")
    # built on a RangeIndex, then labelled: no alignment on the (maybe repeated) index
    df = pd.DataFrame({i: pd.Series(v, dtype=dt) for i, (v, dt) in enumerate(data)}, index=pd.RangeIndex(len(index)))
    df.index, df.columns = index, columns
    attrs = r.node(body["attrs"])
    if type(attrs) is not dict:
        raise EntryError("table attrs are not a dict")
    df.attrs = attrs
    return df


register(pd.DataFrame, "pandas.DataFrame", _encode_frame, _decode_frame)


# -- the entry file -----------------------------------------------------------------------

def digest(manifest, arrays):
    """SHA-256 of an entry (32 bytes, as an array): its ``manifest`` (bytes) and, in the
    order of their names, every array's name, dtype, shape and bytes."""
    h = hashlib.sha256(manifest)
    for name in sorted(arrays):
        a = arrays[name]
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return np.frombuffer(h.digest(), dtype=np.uint8)


def encode(value, what, key):
    """The members of the archive that stores ``value``: ``manifest``, ``digest`` and the
    arrays. ``what`` names the value in messages ("stage hopping") and, with ``key``, is
    recorded so that an entry read under another name is refused."""
    w = Writer(what)
    tree = w.node(value)
    text = json.dumps({"format": FORMAT, "what": what, "key": key, "value": tree}, allow_nan=False,
                      separators=(",", ":")).encode()
    manifest = np.frombuffer(text, dtype=np.uint8)
    return {"manifest": manifest, "digest": digest(text, w.arrays), **w.arrays}


def decode(members, what, key):
    """The value stored in ``members`` (name -> array), after every check; raises
    :class:`EntryError` if one fails."""
    manifest, stored = members.get("manifest"), members.get("digest")
    if manifest is None or stored is None or manifest.dtype != np.uint8 or manifest.ndim != 1:
        raise EntryError("not an entry of the cache (no manifest or digest)")
    text = manifest.tobytes()
    arrays = {k: v for k, v in members.items() if k not in ("manifest", "digest")}
    if stored.dtype != np.uint8 or not np.array_equal(stored, digest(text, arrays)):
        raise EntryError("digest mismatch: the entry was altered or damaged")
    try:
        head = json.loads(text)
    except ValueError as err:
        raise EntryError(f"manifest: {err}") from None
    if type(head) is not dict or set(head) != {"format", "what", "key", "value"}:
        raise EntryError("malformed manifest")
    found = (head["format"], head["what"], head["key"])
    if found != (FORMAT, what, key):
        raise EntryError(f"the entry holds {found}, expected {(FORMAT, what, key)}")
    r = Reader(arrays)
    value = r.node(head["value"])
    if r.used != set(arrays):
        raise EntryError(f"members {sorted(set(arrays) - r.used)} belong to no value")
    return value


def write(path, value, what, key):
    """Store ``value`` at ``path`` atomically (a temporary file in the same folder, then
    ``os.replace``): an interrupted write leaves no entry, never a partial one. A value
    that cannot be stored raises :class:`TypeError` before any file is made."""
    members = encode(value, what, key)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, allow_pickle=False, **members)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read(path, what, key):
    """The value stored at ``path``. Raises ``FileNotFoundError`` if there is none and
    :class:`EntryError` (or another ``ValueError``, ``OSError``, ...) if it fails a check.
    Never unpickles: a member holding pickled objects is refused by numpy."""
    f = np.load(path, allow_pickle=False)
    if not isinstance(f, np.lib.npyio.NpzFile):
        raise EntryError("not an .npz archive")
    with f:
        members = {k: f[k] for k in f.files}
    return decode(members, what, key)


__all__ = ["FORMAT", "ARRAY_KINDS", "EntryError", "Codec", "CODECS", "register", "register_dataclass", "Writer",
           "Reader", "digest", "encode", "decode", "write", "read"]
