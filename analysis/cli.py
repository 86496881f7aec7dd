"""The ``sanddemon`` command line."""

import argparse
from pathlib import Path
import sys
import time

BENCHES = {"hydro": "analysis.bench_hydro"}
SCENES = {"default": "analysis.default_scene"}


def _cmd_run(args):
    import importlib

    import matplotlib
    matplotlib.use("Agg")
    if args.scene not in SCENES:
        raise SystemExit(f"unknown scene {args.scene!r}; built-in scenes: {', '.join(SCENES)}")
    out = Path(args.out) if args.out else Path("results") / args.scene
    t = time.perf_counter()
    importlib.import_module(SCENES[args.scene]).run(out, quick=args.quick)
    print(f"scene {args.scene!r} written to {out}/ in {time.perf_counter() - t:.1f} s (see report.md)")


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
    run.set_defaults(func=_cmd_run)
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
