"""Where the event loop spends its time: cycles per event kind and per phase.

:meth:`particles.Simulation.profile` runs the event loop in its timed variant (the same
loop, compiled a second time with a cycle-counter read around each phase; the untimed
loop carries none of it) and returns an :class:`EventProfile`. Each event is split into

* **handle**: moving the disc to the event and carrying the event out (the collision
  rule, the sawtooth floor, a bounce, a slit passage, a move between cell lists);
* **predict**: the disc's own next event, a full search of its 3 x 3 neighbouring cells
  and its boundaries, or after a cell crossing only the strip of three newly adjacent
  cells;

and three phases are booked apart: **re-prediction** (the partner of a pair collision,
whose pending event the collision discards), **queue** (the tournament-tree updates of
both discs) and **loop** (finding the next event, recording samples, the stop checks).
A *stale* event is a pair event whose partner changed course after it was predicted: it
is popped, found stale, and the disc predicted afresh.

A full prediction is **wasted** when its event never happens: it was made for a pair
event that turned stale, or it was the pending event of a partner that a collision
replaced (unless that pending event was this very collision, seen from the partner's
side). ``wasted_share`` is their number over all full predictions (every event's own
except a cell crossing's strip, plus the re-predictions).

The cycle counter is the CPU's time-stamp counter (constant rate); the seconds are its
ticks scaled by the wall time of the timed calls. Reading it costs a few tens of cycles
per phase: at N = 360 the timed loop ran 3e5 pair collisions in 0.43 s (7.0e5/s) where
``sanddemon bench particles`` measured 7.5e5/s for the plain one, so shares are
reliable and absolute times a slight overestimate. x86 only is checked (rdtsc); other
CPUs may not let user code read their counter.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _layout as L

EVENT_NAMES = ("pair", "floor", "side_wall", "divider_face", "slit_edge",
               "slit_line", "slit_exit", "cell_crossing", "stale")
"""Row names of the per-kind part of :attr:`EventProfile.table`: the engine's event
kinds, then the stale pops. ``divider_face`` is a divider's face met, bounced off or
entered through the slit mouth (``Simulation.counts``: divider_bounce + slit_entry);
``slit_line`` the centre reaching the divider's line in the channel, crossed or turned
back by a window (slit_crossing + ``Simulation.reflections``)."""
PHASE_NAMES = ("re-prediction", "queue", "loop")


@dataclass(frozen=True)
class EventProfile:
    """Time of the event loop by event kind and phase (see the module docstring).

    Attributes
    ----------
    table : pandas.DataFrame
        One row per event kind (``EVENT_NAMES``) and per separate phase
        (``PHASE_NAMES``), columns ``events`` (count), ``per_pair`` (events per pair
        collision), ``handle_ns``, ``predict_ns`` (ns per event of each part; NaN for
        the phases), ``ns_per_event`` and ``share`` (of the loop's total time).
    pair_collisions : int
        Pair collisions in the profiled run.
    repredictions, wasted : int
        Partner re-predictions; wasted full predictions (stale pops and discarded
        pending events).
    wasted_share : float
        ``wasted`` over all full predictions.
    wall_s : float
        Wall time of the timed kernel calls, in seconds.
    ticks_per_s : float
        Cycle-counter ticks per second of wall time (the scale of the ns columns).
    """

    table: pd.DataFrame
    pair_collisions: int
    repredictions: int
    wasted: int
    wasted_share: float
    wall_s: float
    ticks_per_s: float

    @classmethod
    def from_counters(cls, timing, wall_s):
        """The profile of the timed loop's counters ``timing`` (int64, ``N_TIMING`` slots,
        ``_layout.TM_*``) accumulated over ``wall_s`` seconds."""
        rows = L.TIMING_ROWS
        count = timing[L.TM_COUNT:L.TM_COUNT + rows].astype(float)
        handle = timing[L.TM_HANDLE:L.TM_HANDLE + rows].astype(float)
        predict = timing[L.TM_PREDICT:L.TM_PREDICT + rows].astype(float)
        phases = timing[[L.TM_REPREDICT, L.TM_QUEUE, L.TM_LOOP]].astype(float)
        total = handle.sum() + predict.sum() + phases.sum()
        if not (wall_s > 0.0 and total > 0.0):
            raise ValueError(f"a profile needs a timed run; got {total:g} ticks in "
                             f"{wall_s!r} s")
        ns = 1e9 * wall_s / total
        pairs = count[L.EV_PAIR]
        repred = int(timing[L.TM_REPREDICTIONS])
        events = np.concatenate([count, [repred, count.sum(), count.sum()]])
        spent = np.concatenate([handle + predict, phases])
        with np.errstate(invalid="ignore", divide="ignore"):
            table = pd.DataFrame({
                "events": events.astype(np.int64),
                "per_pair": events / pairs if pairs else np.full(events.size, np.nan),
                "handle_ns": np.concatenate([ns * handle / count, np.full(3, np.nan)]),
                "predict_ns": np.concatenate([ns * predict / count, np.full(3, np.nan)]),
                "ns_per_event": ns * spent / events,
                "share": spent / total,
            }, index=pd.Index(EVENT_NAMES + PHASE_NAMES, name="part"))
        wasted = int(count[L.STALE_ROW]) + int(timing[L.TM_WASTED])
        full = count.sum() - count[L.EV_CELL] + repred
        return cls(table=table, pair_collisions=int(pairs), repredictions=repred,
                   wasted=wasted, wasted_share=wasted / full if full else float("nan"),
                   wall_s=float(wall_s), ticks_per_s=total / wall_s)

    def __str__(self):
        t = self.table[self.table["events"] > 0]
        lines = [f"{'part':<16}{'per pair':>10}{'handle ns':>11}{'predict ns':>12}"
                 f"{'ns/event':>10}{'share':>8}"]
        for name, row in t.iterrows():
            h = "" if np.isnan(row.handle_ns) else f"{row.handle_ns:.0f}"
            p = "" if np.isnan(row.predict_ns) else f"{row.predict_ns:.0f}"
            lines.append(f"{name:<16}{row.per_pair:>10.3f}{h:>11}{p:>12}"
                         f"{row.ns_per_event:>10.0f}{100 * row.share:>7.1f}%")
        lines.append(f"{self.pair_collisions} pair collisions in {self.wall_s:.2f} s "
                     f"(timed loop); wasted full predictions {100 * self.wasted_share:.1f} %"
                     f" ({self.wasted} of them)")
        return "\n".join(lines)
