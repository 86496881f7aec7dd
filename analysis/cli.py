"""The ``sanddemon`` command line."""

import argparse
from pathlib import Path
import sys
import time

BENCHES = {"hydro": "analysis.bench_hydro", "stochastic": "analysis.bench_stochastic",
           "particles": "analysis.bench_particles", "rare": "analysis.bench_rare"}


def _cmd_run(args):
    from .run import run_scene
    t = time.perf_counter()
    try:
        rec = run_scene(args.scene, args.out, quick=args.quick, scheduler=args.scheduler,
                        max_workers=args.workers)
    except ValueError as err:
        raise SystemExit(f"sanddemon run: {err}") from None
    print(f"scene {args.scene!r} written to {rec.out}/ in {time.perf_counter() - t:.1f} s "
          f"(computed {len(rec.ran)} stages, {len(rec.cached)} from the cache; see report.md)")


def _cmd_scenes(args):
    from .run import load_scene
    from .scene import builtin_names, builtin_path
    for name in builtin_names():
        sc = load_scene(name)
        print(f"{name:24s} {sc.get('description', '')}")
    print(f"\nbuilt-in scene files live in {builtin_path('default').parent}; copy one to start your own")


def _cmd_figures(args):
    import matplotlib
    matplotlib.use("Agg")
    from reduced import System

    from .figures import bifurcation_figure, profiles_figure
    from .report import save_figure
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    s = System()
    for stem, fig in (("fig2_profiles", profiles_figure(s, 320 / s.W, z_max=1.5)),
                      ("fig3_bifurcation", bifurcation_figure(s, 360 / s.W))):
        for p in save_figure(fig, out, stem):
            print(p)


def _cmd_bench(args):
    import importlib
    importlib.import_module(BENCHES[args.what]).main(args.rest)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="sanddemon", description="The granular Maxwell's demon toolkit.")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scene (default: the paper's theory, Figs. 2 and 3)")
    run.add_argument("scene", nargs="?", default="default")
    run.add_argument("--out", help="output folder (default results/SCENE)")
    run.add_argument("--quick", action="store_true", help="the scene's quick variant")
    run.add_argument("--scheduler", help="Dask scheduler address (default: local processes)")
    run.add_argument("--workers", type=int, help="local worker processes")
    run.set_defaults(func=_cmd_run)
    sc = sub.add_parser("scenes", help="list the built-in scenes")
    sc.set_defaults(func=_cmd_scenes)
    fig = sub.add_parser("figures", help="write the analogues of the paper's Figs. 2 and 3")
    fig.add_argument("--out", default="figures")
    fig.set_defaults(func=_cmd_figures)
    bench = sub.add_parser("bench", help="benchmarks: " + ", ".join(BENCHES))
    bench.add_argument("what", choices=sorted(BENCHES))
    bench.add_argument("rest", nargs=argparse.REMAINDER)
    bench.set_defaults(func=_cmd_bench)
    args = ap.parse_args(argv)
    args.func(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
