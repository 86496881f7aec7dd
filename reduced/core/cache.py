"""A small content-addressed disk cache of numpy arrays.

Entries are keyed by the SHA-256 of a canonical JSON description of their inputs and
written atomically (temporary file + ``os.replace``), so an interrupted run never leaves
a corrupt entry; an entry that fails to load is deleted and recomputed, never trusted.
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
    """The disk cache could not be used; the computation runs (or ran) uncached."""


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


def load(kind, key, path=None):
    """The arrays stored under ``kind/key``, or None if absent or unreadable."""
    f = cache_dir(path) / kind / f"{key}.npz"
    try:
        if not f.is_file():
            return None
    except OSError:  # the folder cannot even be looked at: nothing cached there
        return None
    try:
        with np.load(f, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
        if out.get("key") is None or str(out["key"]) != key:
            raise ValueError("key mismatch")
        return out
    except Exception:  # corrupt or foreign: recompute rather than trust it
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
            np.savez(fh, key=np.array(key), **arrays)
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


__all__ = ["CacheWarning", "cache_dir", "make_key", "load", "save", "usable", "warn_unusable"]
