"""A small content-addressed disk cache of numpy arrays.

Entries are keyed by the SHA-256 of a canonical JSON description of their inputs and
written atomically (temporary file + ``os.replace``), so an interrupted run never leaves
a corrupt entry; an entry that fails to load is deleted and recomputed, never trusted.
The folder is ``$SANDDEMON_CACHE`` or ``~/.cache/sanddemon``.
"""

import hashlib
import json
import os
from pathlib import Path
import tempfile

import numpy as np


def cache_dir(path=None):
    if path not in (None, True, False):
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
    text = json.dumps(_canonical(description), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def load(kind, key, path=None):
    """The arrays stored under ``kind/key``, or None if absent or unreadable."""
    f = cache_dir(path) / kind / f"{key}.npz"
    if not f.exists():
        return None
    try:
        with np.load(f, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
        if out.get("key") is None or str(out["key"]) != key:
            raise ValueError("key mismatch")
        return out
    except Exception:  # corrupt or foreign: recompute rather than trust it
        f.unlink(missing_ok=True)
        return None


def save(kind, key, arrays, path=None):
    folder = cache_dir(path) / kind
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), **arrays)
        os.replace(tmp, folder / f"{key}.npz")
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
