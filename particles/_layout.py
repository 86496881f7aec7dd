"""Index names for the plain arrays the numba kernels share (no logic here).

``prm`` (float64) holds fixed parameters, ``iprm`` (int64) fixed integers, ``clock``
(float64) and ``ist`` (int64) the loop's mutable scalars, ``counts`` (int64) the events
by type. Keeping them in arrays lets one checkpoint be a handful of ``np.savez`` arrays.
"""

# prm: float parameters
R, E, G, VB, H, HALF_S, TC, VEL, XLO, XHI, X0, CW, CH, DZP, DTS = range(15)
N_PRM = 15

# iprm: integer parameters
NX, NZ, MODE, STATIC, CHECK, NPROF, M = range(7)
N_IPRM = 7
MODE_COLUMN, MODE_TWO = 0, 1

# clock: mutable floats
(T, T_OCC, FLOOR_IMPULSE, FLOOR_ENERGY, COLL_LOSS, MAX_OVERLAP, MAX_SLIT_Z, T_AVG0, E_AVG0,
 EDGE_IMPULSE) = range(10)
N_CLOCK = 10

# ist: mutable integers
N_LEFT, EPS_FILL, SAMPLE_K, PROF_SAMPLES, VIOLATIONS, LAST_I, LAST_J, LAST_KIND = range(8)
N_IST = 8

# event kinds (also the first entries of ``counts``)
EV_PAIR, EV_FLOOR, EV_WALL, EV_DIVIDER, EV_EDGE, EV_CROSS, EV_EXIT, EV_CELL = range(8)
# further counters
C_ENTRY, C_STALE, C_TC, C_CUT, C_GRAZE = range(8, 13)
N_COUNTS = 13

COUNT_NAMES = ("pair", "floor", "side_wall", "divider_bounce", "slit_edge",
               "slit_crossing", "slit_exit", "cell_crossing", "slit_entry", "stale",
               "tc_elastic", "cutoff_elastic", "grazing")
