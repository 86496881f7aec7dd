"""Outputs of the pictures: a snapshot of the discs and a GIF movie of their run."""

from ..pictures import snapshot_figure, write_movie
from ..stages import output


@output("disc_snapshot", needs=("disc_movie",), doc="the discs to scale, coloured by speed, at the end of the movie")
def _write_snapshot(values, out, settings):
    v = values["disc_movie"]
    last = v["frames"][-1]
    out.figure(snapshot_figure(last, v["box"]), "disc_snapshot")
    return (f"Snapshot of N = {v['N']} discs (W = {v['W']:g}, h = {v['h']:g}) at t = {last['t']:.4g} of the first "
            f"disc run (seed {v['seed']}); discs drawn to scale, coloured by speed; the wall is drawn where it is "
            f"solid for a disc.")


@output("movie", needs=("disc_movie",), doc="a GIF of the first disc run beside its eps(t)")
def _write_movie(values, out, settings):
    v = values["disc_movie"]
    out.file("disc_movie.gif", lambda path: write_movie(v["frames"], v["box"], path, eps=v["eps"], fps=v["fps"]))
    f = v["frames"]
    return (f"disc_movie.gif: {len(f)} frames from t = {f[0]['t']:.3g} to {f[-1]['t']:.3g} of the first disc run "
            f"(seed {v['seed']}), {v['pair_collisions']} pair collisions in {v['cpu_time']:.1f} s CPU.")
