"""The stage graph: what each output needs, computed once and cached by its inputs.

A *stage* is a function of (a) the scene settings it declares it reads and (b) the values
of the stages it depends on. Its cache key is the hash of its name, its version, those
settings and its dependencies' keys, so rerunning a scene recomputes nothing and changing
one setting recomputes exactly the stages that read it and those downstream of them.
An *output* names the stages it needs and a writer that turns their values into files
(tables, figures) and a paragraph of the report; writers are cheap and always run.

Stage values are pickled to ``$SANDDEMON_CACHE/stages/<key>.pkl`` atomically; an entry
that fails to load is recomputed, not trusted.
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
import pickle
import tempfile
import time

from reduced.cache import cache_dir, make_key


@dataclass(frozen=True)
class Stage:
    name: str
    func: object
    needs: tuple = ()
    reads: tuple = ()        # "section" or "section.key"
    version: int = 1


@dataclass(frozen=True)
class Output:
    name: str
    needs: tuple
    writer: object
    doc: str = ""


STAGES = {}
OUTPUTS = {}


def stage(name, *, needs=(), reads=(), version=1):
    """Register ``func(settings, deps, ctx) -> value`` as a stage."""
    def deco(func):
        STAGES[name] = Stage(name, func, tuple(needs), tuple(reads), version)
        return func
    return deco


def output(name, *, needs, doc=""):
    """Register ``writer(values, out, settings) -> (files, report_text)`` as an output."""
    def deco(func):
        OUTPUTS[name] = Output(name, tuple(needs), func, doc)
        return func
    return deco


def plan(outputs):
    """Stages needed by ``outputs``, dependencies first."""
    order, seen = [], set()

    def visit(name, chain=()):
        if name in chain:
            raise ValueError(f"stage cycle: {' -> '.join(chain + (name,))}")
        if name in seen:
            return
        for dep in STAGES[name].needs:
            visit(dep, chain + (name,))
        seen.add(name)
        order.append(name)

    for out in outputs:
        for name in OUTPUTS[out].needs:
            visit(name)
    return order


def _subset(settings, reads):
    sub = {}
    for path in reads:
        section, _, key = path.partition(".")
        body = settings.get(section, {})
        if key:
            if key in body:
                sub[path] = body[key]
        else:
            sub[path] = dict(sorted(body.items()))
    return sub


def _load(path):
    try:
        with open(path, "rb") as fh:
            return True, pickle.load(fh)
    except FileNotFoundError:
        return False, None
    except Exception:  # truncated or foreign: recompute
        Path(path).unlink(missing_ok=True)
        return False, None


def _store(path, value):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@dataclass
class Context:
    """What a stage may use besides its settings: the executor, run-wide options and
    the cache folder (None when caching is off), which long tasks use to keep their
    finished work and checkpoints (:func:`task_cache`)."""

    executor: object = None
    quick: bool = False
    progress: bool = True
    cache: object = None

    def map(self, func, *iterables, desc=None):
        """``[func(*args) ...]`` in order, on the executor, with a progress bar."""
        items = [list(it) for it in iterables]
        n = len(items[0]) if items else 0
        it = map(func, *items) if self.executor is None else self.executor.map(func, *items)
        if self.progress and n > 1:
            from tqdm.auto import tqdm
            it = tqdm(it, total=n, desc=desc or getattr(func, "__name__", "tasks").strip("_"), unit="task")
        return list(it)


@dataclass
class RunRecord:
    ran: list = field(default_factory=list)
    cached: list = field(default_factory=list)
    keys: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)


def task_cache(cache, kind, description):
    """(path of the finished result, path for checkpoints) of one long task inside a
    stage, keyed by its description, or (None, None) without a cache: a stage killed
    half-way keeps the tasks it finished and resumes the one it was running."""
    if cache is None:
        return None, None
    key = make_key({"kind": kind, **description})[:40]
    folder = Path(cache) / "tasks"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{kind}-{key}.pkl", folder / f"{kind}-{key}.ckpt"


def load_result(path):
    """A task's stored result, or None (absent or unreadable)."""
    if path is None:
        return None
    found, value = _load(path)
    return value if found else None


def store_result(path, value):
    if path is not None:
        _store(Path(path), value)


def run_stages(names, settings, ctx, *, cache=None):
    """Compute (or load) the stages ``names`` in order."""
    rec = RunRecord()
    folder = cache_dir(cache) / "stages"
    if cache is not False and ctx.cache is None:
        ctx.cache = str(cache_dir(cache))
    for name in names:
        st = STAGES[name]
        desc = {"stage": name, "version": st.version, "settings": _subset(settings, st.reads),
                "deps": [rec.keys[d] for d in st.needs]}
        key = make_key(desc)
        rec.keys[name] = key
        path = folder / f"{name}-{key[:32]}.pkl"
        found, value = _load(path) if cache is not False else (False, None)
        if found:
            rec.cached.append(name)
        else:
            t = time.perf_counter()
            value = st.func(_subset(settings, st.reads), {d: rec.values[d] for d in st.needs}, ctx)
            rec.timings[name] = time.perf_counter() - t
            if cache is not False:
                _store(path, value)
            rec.ran.append(name)
        rec.values[name] = value
    return rec
