"""Pictures of the discs: the snapshot draws every disc to scale in its box, the movie has
one frame per recorded instant, and both come out of a scene and the movie command."""

import numpy as np
from matplotlib.collections import EllipseCollection
from PIL import Image

from analysis.cli import main
from analysis.pictures import Box, frame_of, record_frames, snapshot_figure, write_movie
from particles import Simulation
from reduced import System


def _sim():
    s = System(W=0.3)
    return Simulation(s, 30, 0.5, rng=3, T0=s.T_inf(50.0))


def test_the_snapshot_draws_every_disc_at_its_place_and_size():
    sim = _sim()
    sim.run(t=5.0, progress=False)
    f = frame_of(sim)
    fig = snapshot_figure(f, Box.of(sim))
    (coll,) = [c for c in fig.axes[0].collections if isinstance(c, EllipseCollection)]
    np.testing.assert_allclose(coll.get_offsets(), np.column_stack([sim.snapshot().x, sim.snapshot().z]))
    np.testing.assert_allclose(coll._widths, sim.system.r)  # half-widths in data units: radius r
    speeds = np.hypot(sim.snapshot().vx, sim.snapshot().vz)
    np.testing.assert_allclose(coll.get_array(), speeds)
    assert f"n_left = {sim.n_left}" in fig.axes[0].get_title()


def test_the_movie_has_one_frame_per_instant(tmp_path):
    sim = _sim()
    frames = record_frames(sim, 4.0, 5)
    np.testing.assert_allclose([f["t"] for f in frames], [0.0, 1.0, 2.0, 3.0, 4.0])
    eps = sim.eps
    path = write_movie(frames, Box.of(sim), tmp_path / "m.gif", eps=(eps.t.to_numpy(), eps.eps.to_numpy()))
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 5
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(4)
        assert not np.array_equal(first, np.asarray(im.convert("RGB")))  # the discs moved


def test_the_movie_command_writes_a_snapshot_and_a_gif(tmp_path):
    assert main(["movie", "fig4", "--quick", "--out", str(tmp_path)]) == 0
    with Image.open(tmp_path / "disc_movie.gif") as im:
        assert im.n_frames == 12
    assert (tmp_path / "disc_snapshot.png").stat().st_size > 0 and (tmp_path / "disc_snapshot.pdf").exists()
