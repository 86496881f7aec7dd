"""Names of the slots of the engine's small parameter and counter arrays (no logic here).

The per-disc, per-cell and queue arrays have their own names in ``_state.State``; the
scalars live in five short arrays, so that a checkpoint is a handful of ``np.savez``
arrays and the kernels take one state:

``prm`` (float64, fixed), ``iprm`` (int64, fixed), ``clock`` (float64, mutable: the time
and the ledgers), ``ist`` (int64, mutable: loop bookkeeping), ``counts`` (int64: events
by kind, then further counters). ``slits`` (float64, one row per divider) holds each
slit's height and half opening; ``bounds`` (float64) and ``links`` (int64), one row per
compartment, where its discs meet its two x boundaries and what those are.
"""

# prm: float parameters. x_lo, x_hi: the outer side walls' faces for centres (in a ring
# the two ends of the period); period: the length of the box in x (a ring's period)
R, E, G, VB, TC, VEL, XLO, XHI, X0, CW, CH, DZP, DTS, PERIOD = range(14)
N_PRM = 14
PRM_NAMES = ("r", "e", "g", "v_b", "tc", "v_elastic", "x_lo", "x_hi", "grid_x0",
             "cell_width", "cell_height", "profile_dz", "sample_dt", "period")

# slits: one row per divider (two-compartment mode: one divider at x = 0)
SLIT_H, SLIT_HALF = range(2)

# bounds: one row per compartment, the x of its low-x boundary line (a side wall or the
# line x_d of a divider), the face a centre meets there (line + r), the face at the
# high-x side (line - r) and that line
LINE_LO, FACE_LO, FACE_HI, LINE_HI = range(4)
# links: one row per compartment, the divider at its low-x and at its high-x boundary
# (-1: a side wall)
LINK_LO, LINK_HI = range(2)
WALL = -1

# iprm: integer parameters; WIN_LO <= n_left <= WIN_HI is the window of a windowed run;
# NCOMP compartments (1: the column); PAIRS: the pair-resolved rate tables are kept
NX, NZ, NCOMP, RING, STATIC, CHECK, NPROF, M, WIN_LO, WIN_HI, PAIRS = range(11)
N_IPRM = 11
IPRM_NAMES = ("cells_x", "cells_z", "compartments", "ring", "static_floor", "check",
              "profile_bins", "tree_width", "window_lo", "window_hi", "pair_rates")

# clock: mutable floats
(T, FLOOR_IMPULSE, FLOOR_ENERGY, COLL_LOSS, MAX_OVERLAP, T_AVG0, E_AVG0, EDGE_IMPULSE,
 WALL_IMPULSE_X, SLIT_IMPULSE_X) = range(10)
N_CLOCK = 10

# ist: mutable integers
FILL, SAMPLE_K, PROF_SAMPLES, VIOLATIONS, LAST_I, LAST_J, LAST_KIND = range(7)
N_IST = 7

# event kinds (also the first entries of ``counts``)
EV_PAIR, EV_FLOOR, EV_WALL, EV_DIVIDER, EV_EDGE, EV_CROSS, EV_EXIT, EV_CELL = range(8)
N_KINDS = 8
# further counters; C_REFLECT (a crossing refused by the window) is an event too, kept
# after the collapse-guard counters so that the names of the first 13 stay as they were
C_ENTRY, C_STALE, C_TC, C_CUT, C_GRAZE, C_REFLECT = range(8, 14)
N_COUNTS = 14

COUNT_NAMES = ("pair", "floor", "side_wall", "divider_bounce", "slit_edge",
               "slit_crossing", "slit_exit", "cell_crossing", "slit_entry", "stale",
               "tc_elastic", "cutoff_elastic", "grazing")
"""Names of ``counts[:13]`` (``Simulation.counts``); reflections are reported by
``Simulation.crossings`` and ``Simulation.reflections``."""

# timing (the profiled loop, ``_engine.run(..., timing)``): cycle counts per event kind
# (the 8 kinds, then a stale pop at STALE_ROW) of the handler and of the disc's own
# prediction, and the number of events; then the partner's re-prediction after a pair
# collision, the tournament-tree updates, the rest of the loop (next event, samples,
# stop checks), the re-predictions made and those that discarded a pending event other
# than the collision just made (wasted)
STALE_ROW = N_KINDS
TIMING_ROWS = N_KINDS + 1
TM_HANDLE, TM_PREDICT, TM_COUNT = 0, TIMING_ROWS, 2 * TIMING_ROWS
TM_REPREDICT, TM_QUEUE, TM_LOOP, TM_REPREDICTIONS, TM_WASTED = range(3 * TIMING_ROWS,
                                                                    3 * TIMING_ROWS + 5)
N_TIMING = 3 * TIMING_ROWS + 5
