"""Running a scene: resolve what its outputs need, compute or load those stages, write
tables, figures and ``report.md`` (atomically; see ``analysis.report``)."""

from pathlib import Path
import time

import matplotlib

from reduced.core import validation

from . import outputs, scene as scene_mod, studies  # noqa: F401  (register outputs and stages)
from .executors import executor
from .report import OutputFolder, report_text
from .stages import OUTPUTS, STAGES, Context, plan, run_stages, writable
from .style import styled


def load_scene(name_or_path):
    return scene_mod.load(name_or_path, outputs_known=OUTPUTS)


def _output_folder(out):
    """Check the output folder before any work: a folder (made if missing) we can write."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ValueError(f"out: {str(p)!r} exists and is not a folder")
    if not writable(p):
        raise ValueError(f"out: cannot write to {str(p)!r} (permission denied or read-only)")
    return OutputFolder(p)


def read_settings(names, settings):
    """{"section.key": value} of every setting the stages ``names`` read (the report's
    parameters: what the results depend on)."""
    out = {}
    for name in names:
        for path in STAGES[name].reads:
            section, _, key = path.partition(".")
            keys = [key] if key else sorted(settings[section])
            for k in keys:
                out[f"{section}.{k}"] = settings[section][k]
    return dict(sorted(out.items()))


def run_scene(name_or_path, out=None, *, quick=False, scheduler=None, max_workers=None, cache=None,
              progress=True, outputs=None):
    """Run a scene (built-in name or TOML path). Returns the :class:`RunRecord` with the
    stages that ran and those loaded from the cache, ``files`` and ``out``.

    ``outputs``: write these outputs instead of the scene's own (its settings still apply;
    the default folder is then ``results/SCENE-OUTPUT``).

    ``cache``: the cache folder (default ``$SANDDEMON_CACHE`` or ``~/.cache/sanddemon``),
    or False for none. ``max_workers``: local worker processes (>= 1; 1 runs everything
    in this process)."""
    matplotlib.use("Agg")
    if max_workers is not None:
        max_workers = validation.integer("max_workers", max_workers, lo=1)
    sc = load_scene(name_or_path)
    if outputs is not None:
        for item in outputs:
            if item not in OUTPUTS:
                raise ValueError(f"outputs: unknown output {item!r}; known: {sorted(OUTPUTS)}")
        sc = dict(sc, outputs=list(outputs))
    settings = scene_mod.settings(sc, quick=quick)
    ex = settings["executor"]
    default = sc["name"] if outputs is None else f"{sc['name']}-{outputs[-1]}"
    folder = _output_folder(Path(out) if out else Path("results") / default)
    names = plan(sc["outputs"])
    t0 = time.perf_counter()
    with executor(scheduler or ex["scheduler"] or None, max_workers or ex["max_workers"] or None) as pool:
        rec = run_stages(names, settings, Context(executor=pool, quick=quick, progress=progress), cache=cache)
        where = pool.report()  # while a Dask client still answers
    folder.begin(f"sanddemon run {sc['name']}")
    sections = []
    with styled():
        for name in sc["outputs"]:
            o = OUTPUTS[name]
            sections.append((f"{name}: {o.doc}", o.writer(rec.values, folder, settings)))
    timings = {f"stage {k}": v for k, v in rec.timings.items()}
    timings["total"] = time.perf_counter() - t0
    sections.append(("Executor", where))
    sections.append(("Stages", f"computed: {', '.join(rec.ran) or 'none'}; from the cache: "
                               f"{', '.join(rec.cached) or 'none'}." + (" (quick variant)" if quick else "")
                     + ("" if rec.cache is not None else " Caching was off for this run.")))
    params = read_settings(names, settings)
    seeds = {k: v for k, v in params.items() if k.endswith(".seed")}
    folder.text("report.md", report_text(f"sanddemon scene {sc['name']}: {sc.get('description', '')}",
                                         sections, params, timings, seeds))
    folder.finish()
    rec.files = folder.files
    rec.out = folder.path
    return rec
