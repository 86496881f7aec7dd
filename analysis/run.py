"""Running a scene: resolve what its outputs need, compute or load those stages, write
tables, figures and ``report.md``."""

from pathlib import Path
import time

import matplotlib

from . import scene as scene_mod
from . import studies  # noqa: F401  (registers stages and outputs)
from .executors import executor
from .report import write_report
from .stages import OUTPUTS, Context, plan, run_stages


def load_scene(name_or_path):
    return scene_mod.load(name_or_path, outputs_known=OUTPUTS)


def run_scene(name_or_path, out=None, *, quick=False, scheduler=None, max_workers=None, cache=None,
              progress=True):
    """Run a scene (built-in name or TOML path). Returns the :class:`RunRecord` with the
    stages that ran and those loaded from the cache."""
    matplotlib.use("Agg")
    sc = load_scene(name_or_path)
    settings = scene_mod.settings(sc, quick=quick)
    ex = settings.get("executor", {})
    out = Path(out) if out else Path("results") / sc["name"]
    out.mkdir(parents=True, exist_ok=True)
    names = plan(sc["outputs"])
    t0 = time.perf_counter()
    with executor(scheduler or ex.get("scheduler"), max_workers or ex.get("max_workers")) as pool:
        rec = run_stages(names, settings, Context(executor=pool, quick=quick, progress=progress), cache=cache)
    sections, files = [], []
    for name in sc["outputs"]:
        o = OUTPUTS[name]
        f, text = o.writer({k: rec.values[k] for k in rec.values}, out, settings)
        files += f
        sections.append((f"{name}: {o.doc}", text))
    timings = {f"stage {k}": v for k, v in rec.timings.items()}
    timings["total"] = time.perf_counter() - t0
    sections.append(("Stages", f"computed: {', '.join(rec.ran) or 'none'}; from the cache: "
                               f"{', '.join(rec.cached) or 'none'}." + (" (quick variant)" if quick else "")))
    seeds = {f"{sec}.seed": body["seed"] for sec, body in settings.items() if isinstance(body, dict) and "seed" in body}
    write_report(out, f"sanddemon scene {sc['name']}: {sc.get('description', '')}", sections,
                 {f"{sec}.{k}": v for sec, body in settings.items() for k, v in body.items()}, timings, seeds)
    rec.files = files + ["report.md"]
    rec.out = out
    return rec
