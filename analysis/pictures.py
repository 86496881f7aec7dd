"""Pictures of the discs: a snapshot of the simulation drawn to scale, and a movie of a
run beside its eps(t), written as an animated GIF with matplotlib's Pillow writer (no
ffmpeg needed).

A *frame* is what one instant needs: ``{"t", "x", "z", "speed"}`` (arrays over the discs);
:func:`frame_of` takes it from a ``particles.Simulation``. The *box* is drawn from a
:class:`Box`: the floor, the side walls and, in the two-compartment geometry, the
dividing wall with its slit. The wall is drawn where it is solid for a disc: the engine
bars disc centres from |x| < r outside |z - h| < S/2, i.e. a wall of zero thickness that
ends at z = h - S/2 - r and resumes at z = h + S/2 + r (docs/physics.md, 'The disc
simulation').
"""

from dataclasses import dataclass

import numpy as np
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure

from .codec import register_dataclass
from .style import CMAP, time_label


@register_dataclass  # a stage value (the movie's), stored in the cache by its fields
@dataclass(frozen=True)
class Box:
    """What is drawn around the discs: compartment width ``W``, disc radius ``r``, slit
    height ``h`` and opening ``S``, ``two`` compartments or one column, and the top of the
    view ``z_top``."""

    W: float
    r: float
    h: float
    S: float
    two: bool
    z_top: float

    @classmethod
    def of(cls, sim, z_top=None):
        """The box of a ``particles.Simulation`` (view up to ``z_top``, default: above the
        slit and 98% of the discs)."""
        s = sim.system
        two = sim.mode == "two-compartment"
        if z_top is None:
            z = sim.snapshot().z.to_numpy()
            z_top = max(float(np.quantile(z, 0.98)) * 1.3, (sim.h + s.S) * 1.2 if two else 0.0, 10 * s.r)
        return cls(s.W, s.r, sim.h, s.S, two, float(z_top))

    @property
    def x_range(self):
        return (-self.W, self.W) if self.two else (0.0, self.W)


def frame_of(sim):
    """The frame of a simulation now: time, centres and speeds."""
    snap = sim.snapshot()
    return {"t": sim.t, "x": snap.x.to_numpy(), "z": snap.z.to_numpy(),
            "speed": np.hypot(snap.vx.to_numpy(), snap.vz.to_numpy())}


def _draw_box(ax, box):
    lo, hi = box.x_range
    wall = dict(color="0.25", lw=1.6, solid_capstyle="butt")
    ax.plot([lo, hi], [0.0, 0.0], **wall)
    ax.plot([lo, lo], [0.0, box.z_top], **wall)
    ax.plot([hi, hi], [0.0, box.z_top], **wall)
    if box.two:
        gap_lo = box.h - box.S / 2 - box.r
        gap_hi = box.h + box.S / 2 + box.r
        ax.plot([0.0, 0.0], [0.0, max(gap_lo, 0.0)], **wall)
        if gap_hi < box.z_top:
            ax.plot([0.0, 0.0], [gap_hi, box.z_top], **wall)
        ax.annotate("slit", (0.0, box.h), xytext=(6, 0), textcoords="offset points", va="center", fontsize=7,
                    color="0.25")
    ax.set_xlim(lo - 0.02 * box.W, hi + 0.02 * box.W)
    ax.set_ylim(-0.02 * box.z_top, box.z_top)
    ax.set_aspect("equal")
    ax.set_xlabel("x  [L]")
    ax.set_ylabel("height z  [L]")


def _discs(ax, frame, box, vmax):
    d = 2.0 * box.r
    n = frame["x"].size
    coll = EllipseCollection(np.full(n, d), np.full(n, d), np.zeros(n), units="xy",
                             offsets=np.column_stack([frame["x"], frame["z"]]), offset_transform=ax.transData,
                             cmap=CMAP, linewidths=0)
    coll.set_array(frame["speed"])
    coll.set_clim(0.0, vmax)
    ax.add_collection(coll)
    return coll


def _size(box, extra_width=0.0, longest=5.5):
    """Figure size (inches) that fits the box at equal aspect, its longer side ``longest``."""
    lo, hi = box.x_range
    aspect = box.z_top / (hi - lo)
    w, h = (longest, longest * aspect) if aspect < 1 else (longest / aspect, longest)
    return (max(w, 2.5) + extra_width, max(h, 1.8) + 0.7)


def _left_count(frame):
    return int(np.sum(frame["x"] < 0.0))


def snapshot_figure(frame, box, *, vmax=None, title=None):
    """The discs of one frame to scale, coloured by speed, in their box."""
    vmax = vmax or float(np.quantile(frame["speed"], 0.99)) or 1.0
    fig = Figure(figsize=_size(box, extra_width=1.3), layout="constrained")
    ax = fig.subplots()
    coll = _discs(ax, frame, box, vmax)
    _draw_box(ax, box)
    fig.colorbar(coll, ax=ax, label="speed |v|  [(Lg)^1/2]", shrink=0.8)
    n = frame["x"].size
    if title is None:
        title = f"t = {frame['t']:.4g}, N = {n}" + (f", n_left = {_left_count(frame)}" if box.two else "")
    ax.set_title(title)
    return fig


def write_movie(frames, box, path, *, eps=None, fps=12, dpi=90):
    """Write the frames as an animated GIF at ``path``: the discs (coloured by speed) and,
    if ``eps`` = (t, eps) is given, eps(t) up to each frame's time beside them.

    The static parts (box, axes, colour bar, the whole eps(t) in grey) are drawn once;
    each frame redraws only the discs, the title and the growing curve onto that
    background (blitting), then Pillow (matplotlib's own image library; no ffmpeg) writes
    the GIF: about ten times faster than redrawing the figure for every frame."""
    from PIL import Image

    vmax = float(np.quantile(np.concatenate([f["speed"] for f in frames]), 0.99)) or 1.0
    w, h = _size(box, extra_width=1.3, longest=4.0)
    fig = Figure(figsize=(w + (3.5 if eps is not None else 0.0), h), dpi=dpi, layout="constrained")
    if eps is not None:
        ax, bx = fig.subplots(1, 2, width_ratios=[w, 3.5])
    else:
        ax, bx = fig.subplots(), None
    coll = _discs(ax, frames[0], box, vmax)
    _draw_box(ax, box)
    fig.colorbar(coll, ax=ax, label="speed |v|", shrink=0.8)
    title = ax.set_title("t = 0")
    moving = [coll, title]
    if bx is not None:
        t_all, e_all = (np.asarray(a) for a in eps)
        bx.plot(t_all, e_all, color="0.8", lw=0.6)
        (line,) = bx.plot([], [], color="C0", lw=0.9)
        (dot,) = bx.plot([], [], "o", color="C3", ms=4)
        bx.set_xlim(t_all[0], t_all[-1])
        bx.set_ylim(-0.5, 0.5)
        bx.axhline(0.0, color="0.5", lw=0.5)
        bx.set_xlabel(time_label())
        bx.set_ylabel("eps = n_left/N - 1/2")
        moving += [line, dot]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # lays the figure out once
    fig.set_layout_engine("none")
    if bx is not None:
        dot.set_clip_on(False)  # the last frame's dot sits on the right edge (after the layout: an empty
        # unclipped line has no extent to lay out)
    for a in moving:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for f in frames:
        canvas.restore_region(background)
        coll.set_offsets(np.column_stack([f["x"], f["z"]]))
        coll.set_array(f["speed"])
        title.set_text(f"t = {f['t']:.4g}" + (f", n_left = {_left_count(f)}" if box.two else ""))
        if bx is not None:
            sel = t_all <= f["t"]
            line.set_data(t_all[sel], e_all[sel])
            dot.set_data(t_all[sel][-1:], e_all[sel][-1:])
        for a in moving:
            a.axes.draw_artist(a)
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))
    images[0].save(str(path), format="GIF", save_all=True, append_images=images[1:],
                   duration=round(1000 / fps), loop=0)
    return path


def record_frames(sim, t_end, n_frames):
    """Run ``sim`` for ``t_end`` and return ``n_frames`` frames evenly spaced in time (the
    first at the start)."""
    n_frames = int(n_frames)
    frames = [frame_of(sim)]
    dt = t_end / max(n_frames - 1, 1)
    t0 = sim.t
    for k in range(1, n_frames):
        sim.run(until=t0 + k * dt, progress=False)
        frames.append(frame_of(sim))
    return frames


__all__ = ["Box", "frame_of", "snapshot_figure", "write_movie", "record_frames"]
