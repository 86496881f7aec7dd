"""Names of the slots of the engine's small parameter and counter arrays (no logic here).

The per-disc, per-cell and queue arrays have their own names in ``_state.State``; the
scalars live in five short arrays, so that a checkpoint is a handful of ``np.savez``
arrays and the kernels take one state:

``prm`` (float64, fixed), ``iprm`` (int64, fixed), ``clock`` (float64, mutable: the time
and the ledgers), ``ist`` (int64, mutable: occupation and loop bookkeeping), ``counts``
(int64: events by kind, then further counters). ``slits`` (float64, one row per divider)
holds each slit's height and half opening.
"""

# prm: float parameters
R, E, G, VB, TC, VEL, XLO, XHI, X0, CW, CH, DZP, DTS = range(13)
N_PRM = 13
PRM_NAMES = ("r", "e", "g", "v_b", "tc", "v_elastic", "x_lo", "x_hi", "grid_x0",
             "cell_width", "cell_height", "profile_dz", "sample_dt")

# slits: one row per divider (two-compartment mode: one divider at x = 0)
SLIT_H, SLIT_HALF = range(2)

# iprm: integer parameters; WIN_LO <= n_left <= WIN_HI is the window of a windowed run
NX, NZ, MODE, STATIC, CHECK, NPROF, M, WIN_LO, WIN_HI = range(9)
N_IPRM = 9
IPRM_NAMES = ("cells_x", "cells_z", "mode", "static_floor", "check", "profile_bins",
              "tree_width", "window_lo", "window_hi")
MODE_COLUMN, MODE_TWO = 0, 1

# clock: mutable floats
(T, T_OCC, FLOOR_IMPULSE, FLOOR_ENERGY, COLL_LOSS, MAX_OVERLAP, MAX_SLIT_Z, T_AVG0, E_AVG0,
 EDGE_IMPULSE, WALL_IMPULSE_X, SLIT_IMPULSE_X) = range(12)
N_CLOCK = 12

# ist: mutable integers
N_LEFT, EPS_FILL, SAMPLE_K, PROF_SAMPLES, VIOLATIONS, LAST_I, LAST_J, LAST_KIND = range(8)
N_IST = 8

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
