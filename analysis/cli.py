"""The ``sanddemon`` command line.

Every subcommand, the benchmarks included, parses its arguments with argparse:
``--help`` prints its usage and exits 0 before any work, an unknown or malformed option
prints one line ``sanddemon ...: error`` and exits 2. Usage errors of a scene (an unknown
or invalid scene, a bad setting, an output folder that cannot be written, an
unreachable scheduler) print one line ``sanddemon run: ...`` and exit with code 2;
Ctrl-C exits with 130 after the workers are stopped (finished stages and tasks stay in
the cache, so a rerun resumes).
"""

import argparse
import sys
import time

BENCHES = {"hydro": "analysis.bench_hydro", "stochastic": "analysis.bench_stochastic",
           "particles": "analysis.bench_particles", "rare": "analysis.bench_rare", "rates": "analysis.bench_rates"}


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``prog: message``, exit code 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message}\n")


def bench_parser(what, doc):
    """The parser of ``sanddemon bench WHAT``; ``doc``, the benchmark module's docstring,
    is its description."""
    return Parser(prog=f"sanddemon bench {what}", description=doc,
                  formatter_class=argparse.RawDescriptionHelpFormatter)


def positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def _scene(command, interrupted, **kwargs):
    """``run_scene(**kwargs)``, with usage errors and Ctrl-C turned into exit codes:
    (record, None) or (None, exit code)."""
    from .run import run_scene
    try:
        return run_scene(**kwargs), None
    except ValueError as err:
        print(f"sanddemon {command}: {err}", file=sys.stderr)
        return None, 2
    except KeyboardInterrupt:
        print(f"sanddemon {command}: {interrupted}", file=sys.stderr)
        return None, 130


def _cmd_run(args):
    t = time.perf_counter()
    rec, code = _scene("run", "interrupted; finished stages are cached, rerun to resume",
                       name_or_path=args.scene, out=args.out, quick=args.quick, scheduler=args.scheduler,
                       max_workers=args.workers)
    if rec is None:
        return code
    print(f"scene {args.scene!r} written to {rec.out}/ in {time.perf_counter() - t:.1f} s "
          f"(computed {len(rec.ran)} stages, {len(rec.cached)} from the cache; see report.md)")
    return 0


def _cmd_movie(args):
    """A snapshot and a GIF of a scene's first disc run (its [discs] and [movie] settings);
    a scene without a [discs] section is refused (it has no disc run to show)."""
    from .run import load_scene
    try:
        sc = load_scene(args.scene)
    except ValueError as err:
        print(f"sanddemon movie: {err}", file=sys.stderr)
        return 2
    if "discs" not in sc["settings"]:
        print(f"sanddemon movie: scene {sc['name']!r} runs no discs (it has no [discs] section), so there is "
              f"no disc run to film\n  the built-in scenes with disc runs: {', '.join(disc_scenes())}; "
              "or add a [discs] section to the scene", file=sys.stderr)
        return 2
    rec, code = _scene("movie", "interrupted", name_or_path=args.scene, out=args.out, quick=args.quick,
                       max_workers=1, outputs=["disc_snapshot", "movie"])
    if rec is None:
        return code
    print(f"{rec.out / 'disc_movie.gif'} and {rec.out / 'disc_snapshot.png'} written")
    return 0


def disc_scenes():
    """The built-in scenes with a ``[discs]`` section (those ``sanddemon movie`` can film)."""
    from .run import load_scene
    from .scene import builtin_names
    return [name for name in builtin_names() if "discs" in load_scene(name)["settings"]]


def _cmd_scenes(args):
    from .run import load_scene
    from .scene import builtin_names, builtin_path
    for name in builtin_names():
        sc = load_scene(name)
        print(f"{name:24s} {sc.get('description', '')}")
    print(f"\nbuilt-in scene files live in {builtin_path('default').parent}; copy one to start your own")
    return 0


def _cmd_bench(args):
    import importlib
    importlib.import_module(BENCHES[args.what]).main(args.rest)
    return 0


def main(argv=None):
    ap = Parser(prog="sanddemon", description="The granular Maxwell's demon toolkit.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)
    run = sub.add_parser("run", help="run a scene (default: the paper's theory, Figs. 2 and 3)")
    run.add_argument("scene", nargs="?", default="default")
    run.add_argument("--out", help="output folder (default results/SCENE)")
    run.add_argument("--quick", action="store_true", help="the scene's quick variant")
    run.add_argument("--scheduler", help="Dask scheduler address (default: local processes)")
    run.add_argument("--workers", type=positive_int, help="local worker processes (>= 1)")
    run.set_defaults(func=_cmd_run)
    mv = sub.add_parser("movie", help="a snapshot and a GIF movie of a scene's first disc run")
    mv.add_argument("scene", nargs="?", default="fig4")
    mv.add_argument("--out", help="output folder (default results/SCENE-movie)")
    mv.add_argument("--quick", action="store_true", help="the scene's quick variant")
    mv.set_defaults(func=_cmd_movie)
    sc = sub.add_parser("scenes", help="list the built-in scenes")
    sc.set_defaults(func=_cmd_scenes)
    bench = sub.add_parser("bench", help="benchmarks: " + ", ".join(BENCHES),
                           epilog="'sanddemon bench WHAT --help' gives the options of each benchmark")
    bench.add_argument("what", choices=sorted(BENCHES))
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options of the benchmark")
    bench.set_defaults(func=_cmd_bench)
    args, extra = ap.parse_known_args(argv)
    if extra:  # refused by the subcommand, which names itself
        {"run": run, "movie": mv, "scenes": sc}[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
