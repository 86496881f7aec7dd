"""A small content-addressed disk cache of numpy arrays.

Entries are keyed by the SHA-256 of a canonical JSON description of their inputs and
written atomically (temporary file + ``os.replace``), so an interrupted run never leaves
a corrupt entry. An entry is an ``.npz`` archive of plain arrays, read with
``allow_pickle=False``; beside the arrays it holds its key (the hash of the inputs that
made it) and a checksum of that key and of every array's name, dtype, shape and bytes
(:func:`checksum`). An entry that fails to load, is stored under another key or whose
content no longer matches its checksum (an array altered in place, a damaged file) is
deleted and recomputed with a :class:`CacheWarning`, never trusted.
The folder is the ``cache=`` path of a call, else ``$SANDDEMON_CACHE``, else
``~/.cache/sanddemon``.

A cache that cannot be written (the folder is a file, lies on a read-only file system,
or is not ours to write) never costs the work it was to keep: :func:`usable` tells before
the work starts, so that the caller runs uncached with one :class:`CacheWarning`, and
:func:`save` warns instead of raising if writing fails anyway.
"""

import hashlib
import json
import os
from pathlib import Path
import tempfile
import warnings

import numpy as np


class CacheWarning(UserWarning):
    """The disk cache could not be used, or an entry of it was not; the computation runs
    (or ran) uncached."""


class _Unchecked(ValueError):
    """An entry without a checksum."""


_UNCHECKED = set()  # kinds whose entries without a checksum were reported


def cache_dir(path=None):
    """The cache folder: ``path`` if it is a path, else ``$SANDDEMON_CACHE``, else
    ``~/.cache/sanddemon`` (``path`` may be None, True or False for the default)."""
    if path not in (None, True, False):
        if not isinstance(path, (str, os.PathLike)) or isinstance(path, bool):
            raise ValueError(f"cache must be True, False or a folder path, got {path!r}")
        return Path(path)
    env = os.environ.get("SANDDEMON_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "sanddemon"


def _canonical(obj):
    if isinstance(obj, np.ndarray):
        return [float(x).hex() for x in obj.ravel()] + [list(obj.shape)]
    if isinstance(obj, float):
        return obj.hex()
    if isinstance(obj, dict):
        return {k: _canonical(v) for k, v in sorted(obj.items())}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    return obj


def make_key(description):
    """SHA-256 (hex) of a canonical JSON form of ``description`` (dicts, lists, floats
    by their exact hex value, arrays element by element)."""
    text = json.dumps(_canonical(description), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def checksum(key, arrays):
    """SHA-256 (hex) of an entry: its ``key`` and, in the order of their names, every
    array's name, dtype, shape and bytes."""
    h = hashlib.sha256(key.encode())
    for name in sorted(arrays):
        a = np.asarray(arrays[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _verified(f, key):
    """The arrays of the entry file ``f`` once it passed its checks (else ValueError)."""
    with np.load(f, allow_pickle=False) as data:
        out = {k: data[k] for k in data.files}
    stored, digest = out.pop("key", None), out.pop("checksum", None)
    if stored is None or str(stored) != key:
        raise ValueError("stored under another key")
    if digest is None:
        raise _Unchecked("written without a checksum, by an older version")
    if str(digest) != checksum(key, out):
        raise ValueError("its content does not match its checksum")
    return out


def load(kind, key, path=None):
    """The arrays stored under ``kind/key``, or None if absent, unreadable, stored under
    another key or altered since it was written (then deleted, with a :class:`CacheWarning`;
    entries of an older version without a checksum: one warning per kind)."""
    f = cache_dir(path) / kind / f"{key}.npz"
    try:
        if not f.is_file():
            return None
    except OSError:  # the folder cannot even be looked at: nothing cached there
        return None
    try:
        return _verified(f, key)
    except Exception as err:  # corrupt, foreign or altered: recompute rather than trust it
        old = isinstance(err, _Unchecked)
        if not old or kind not in _UNCHECKED:
            _UNCHECKED.update([kind] if old else [])
            what = f"the {kind} entries" if old else f"the cache entry {kind}/{f.name}"
            warnings.warn(f"{what} in {f.parent.parent} not used ({err}); recomputed", CacheWarning, stacklevel=2)
        try:
            f.unlink(missing_ok=True)
        except OSError:
            pass
        return None


def usable(kind, path=None):
    """Whether entries of ``kind`` can be written: the folder is created if needed and a
    temporary file written and removed. Returns ``(True, "")`` or ``(False, reason)``."""
    folder = cache_dir(path) / kind
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        return False, f"{folder}: {err.strerror or err}"
    return True, ""


def warn_unusable(reason, stacklevel=3):
    """Issue the one :class:`CacheWarning` of a call that runs uncached."""
    warnings.warn(f"disk cache not writable ({reason}); running uncached (set cache=False, another "
                  "cache= folder or $SANDDEMON_CACHE)", CacheWarning, stacklevel=stacklevel)


def save(kind, key, arrays, path=None):
    """Store ``arrays`` under ``kind/key`` atomically. Returns True if stored; if writing
    fails, warns (:class:`CacheWarning`) and returns False, so the caller keeps its result."""
    folder = cache_dir(path) / kind
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, allow_pickle=False, key=np.array(key), checksum=np.array(checksum(key, arrays)), **arrays)
        os.replace(tmp, folder / f"{key}.npz")
        return True
    except OSError as err:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        warn_unusable(f"{folder}: {err.strerror or err}")
        return False
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise


__all__ = ["CacheWarning", "cache_dir", "make_key", "checksum", "load", "save", "usable", "warn_unusable"]
