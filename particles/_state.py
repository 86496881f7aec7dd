"""The engine's state: one named tuple of arrays, its allocation and the seeded initial
state (plain numpy, no validation); and :class:`Stop`, the stop conditions of one call
of the event loop.

The kernels take the whole :class:`State` as one argument and read its arrays by name,
so no two arrays can be swapped at a call. A ring's state is a :class:`RingState` (the
same fields): the kernels are compiled once per type, so the periodic bookkeeping of a
ring costs a row nothing. K compartments (1: the column), D dividers (K - 1 in a row,
K in a ring, 0 in the column); per disc i (length N unless said):

========================  ==========================================================
``x, z, vx, vz``          position and velocity, valid at the disc's own clock
``t_disc``                that clock: a disc is advanced only when it takes part in an
                          event (between events it flies on its parabola)
``t_collided``            time of its last pair collision (TC model; -inf before)
``version``               number of changes of its trajectory: a pair prediction made
                          against an older version of the partner is stale
``side``                  its compartment k (0 the leftmost, or the column; K = 2:
                          0 left, 1 right)
``in_slit``               d + 1 while the centre is inside the channel |x - x_d| < r of
                          divider d's slit, else 0
``cell``                  its cell; ``cell_next``, ``cell_prev`` the doubly linked list
                          of that cell, whose first disc is ``cell_head[cell]``
``event_time, _kind,      its earliest physical event (kind from ``_layout.EV_*``; arg
_arg``                    the partner of a pair; for a wall or divider face the side
                          of the compartment it lies on (0 low x, 1 high x); for a slit
                          edge 0 lower, 1 upper; else -1) and
``partner_version``       the partner's version when it was predicted
``next_time, _kind,       its next event: the physical one or, if earlier, leaving its
_arg``                    cell (arg: the direction 0 -x, 1 +x, 2 -z, 3 +z).
                          ``next_time`` has the tournament tree's width m (a power of
                          two >= N), padded with inf
``tree``                  (2m,) tournament tree over ``next_time``: ``tree[1]`` is the
                          disc whose event comes next
``prm, iprm, clock,       parameters, time, ledgers and counters by named slot
ist, counts``             (``_layout``)
``slits``                 (D, 2): height and half opening of each divider's slit;
                          divider d joins compartments d (low x) and d + 1 mod K
``bounds, links``         (K, 4), (K, 2): per compartment, its boundary lines and the
                          faces its centres meet, and the divider at each end (-1: a
                          side wall)
``occupation``            (K,): discs in each compartment now
``t_changed``             (K,): when each compartment's occupation last changed (or
                          was last booked)
``max_offset``            (D,): largest |z - h_d| of a centre crossing divider d
``prof``                  (K, bins, 3): per compartment and height bin, disc-samples,
                          sum vx^2, sum vz^2
``occ_time``              (K, N + 1): time compartment k spent holding n discs
``crossed, reflected``    (D, 2, N + 1): crossings of divider d's slit out of its low-x
                          (0) or high-x (1) compartment while that one held n discs, and
                          the attempts a window turned back
``pair_time``             (P, N + 1, N + 1): time divider d's two compartments held
                          (a, b) discs; P = D if the pair-resolved tables are kept,
                          else 0
``pair_crossed``          (P, 2, N + 1, N + 1): crossings out of either compartment
                          while they held (a, b)
``t_pair``                (P,): when divider d's pair last changed (or was booked)
========================  ==========================================================
"""

from collections import namedtuple

import numpy as np

from . import _layout as L

FIELDS = ("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side", "in_slit",
          "cell", "cell_next", "cell_prev", "cell_head",
          "event_time", "event_kind", "event_arg", "partner_version",
          "next_time", "next_kind", "next_arg", "tree",
          "prm", "iprm", "slits", "bounds", "links", "clock", "ist", "counts",
          "occupation", "t_changed", "max_offset",
          "prof", "occ_time", "crossed", "reflected", "pair_time", "pair_crossed", "t_pair")

State = namedtuple("State", FIELDS)
RingState = namedtuple("RingState", FIELDS)
"""The state of a ring: the fields of :class:`State`; its own type makes the kernels
compile a separate, periodic variant."""

Stop = namedtuple("Stop", ("t_end", "pair_target", "max_events", "k", "n_lo", "n_hi"))
"""The stop conditions of one call of the event loop (``_engine.run``), not part of the
state (a checkpoint holds none of them): the time ``t_end`` (float), ``pair_target`` pair
collisions in total, ``max_events`` events in this call, or a slit crossing that leaves
compartment ``k`` holding ``<= n_lo`` or ``>= n_hi`` discs (ints). Build it with
:func:`stop_conditions`, which fixes the types (one compiled variant)."""


def stop_conditions(t_end, pair_target, max_events, k, n_lo, n_hi):
    """The :class:`Stop` of a kernel call, its fields cast to float and int."""
    return Stop(float(t_end), int(pair_target), int(max_events), int(k), int(n_lo),
                int(n_hi))

FLOAT_FIELDS = frozenset(("x", "z", "vx", "vz", "t_disc", "t_collided", "event_time",
                          "next_time", "prm", "slits", "bounds", "clock", "t_changed",
                          "max_offset", "prof", "occ_time", "pair_time", "t_pair"))
"""Fields of dtype float64."""

INDEX_FIELDS = frozenset(("side", "in_slit", "cell", "cell_prev", "event_kind", "event_arg",
                          "next_kind", "next_arg"))
"""Fields of dtype int32: disc and cell indices, kinds and flags that the inner loops do
not chase (N and the cell count stay below 2**31). The cell lists' forward links, their
heads and the tournament tree stay int64: as int32 they made the pair scan and the tree
updates 20 % slower (sign extensions on the critical path of a pointer chase). The
version counters are int64 too (they only grow)."""


INDEX_MAX = np.iinfo(np.int32).max - 1
"""The largest N or cell count the int32 index fields hold (with -1 as "none")."""


def dtype_of(name):
    """The dtype of field ``name``."""
    return np.float64 if name in FLOAT_FIELDS else (np.int32 if name in INDEX_FIELDS
                                                    else np.int64)


def state_type(ring):
    """The named tuple class of a row (or column) or of a ring."""
    return RingState if ring else State


def tree_width(N):
    """The tournament tree's width: the smallest power of two >= N."""
    m = 1
    while m < N:
        m *= 2
    return m


def dividers_of(K, ring):
    """Number of dividers of K compartments (0 for the column, K = 1)."""
    return K if ring else K - 1


def shapes(N, m, cells, bins, K, ring, pairs):
    """The shape of every field for N discs, tree width m, the cell count, the profile
    bins, K compartments in a row or a ring, with or without the pair-resolved tables."""
    D = dividers_of(K, ring)
    P, n = (D, N + 1) if pairs else (0, 0)
    disc = ("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side", "in_slit",
            "cell", "cell_next", "cell_prev", "event_time", "event_kind", "event_arg",
            "partner_version", "next_kind", "next_arg")
    out = {k: (N,) for k in disc}
    out.update(cell_head=(cells,), next_time=(m,), tree=(2 * m,), prm=(L.N_PRM,),
               iprm=(L.N_IPRM,), slits=(D, 2), bounds=(K, 4), links=(K, 2),
               clock=(L.N_CLOCK,), ist=(L.N_IST,), counts=(L.N_COUNTS,), occupation=(K,),
               t_changed=(K,), max_offset=(D,), prof=(K, bins, 3), occ_time=(K, N + 1),
               crossed=(D, 2, N + 1), reflected=(D, 2, N + 1), pair_time=(P, n, n),
               pair_crossed=(P, 2, n, n), t_pair=(P,))
    return out


def bytes_needed(N, cells, bins, K, ring=False, pairs=False):
    """Bytes of a state's arrays."""
    m = tree_width(N)
    return sum(np.dtype(dtype_of(k)).itemsize * float(np.prod(s, dtype=float))
               for k, s in shapes(N, m, cells, bins, K, ring, pairs).items())


def pair_bytes(N, K, ring):
    """Bytes of the pair-resolved rate tables (time and crossings per pair of
    occupations, for every divider)."""
    return 8.0 * 3.0 * dividers_of(K, ring) * float(N + 1) ** 2


def box(K, W):
    """x of the K + 1 boundary lines of K compartments of width W: the column (K = 1)
    spans 0 < x < W, K >= 2 compartments are centred on x = 0 (two: the divider at
    x = 0 exactly)."""
    if K == 1:
        return np.array([0.0, W])
    return (np.arange(K + 1) - K / 2) * W


def parameters(*, r, e, g, v_b, W, S, h, K, ring, tc, v_elastic, static_floor, check,
               sample_dt, profile_dz, profile_bins, grid_height, cell_size, N, window,
               pairs):
    """The fixed parameter arrays (prm, iprm, slits, bounds, links) of a box: K
    compartments of width W side by side (K = 1: the column 0 < x < W), in a row with
    side walls at both ends or in a ring (periodic in x, the K-th divider at the period's
    ends), slit heights ``h`` (one per divider), a cell grid from ``cell_size`` and
    ``grid_height``, the window ``(lo, hi)`` of n_left."""
    lines = box(K, W)
    x0, lx = float(lines[0]), K * W
    nx = max(1, int(lx / cell_size))
    nz = max(2, int(grid_height / cell_size))
    prm = np.zeros(L.N_PRM)
    prm[[L.R, L.E, L.G, L.VB, L.TC, L.VEL]] = r, e, g, v_b, tc, v_elastic
    prm[L.XLO], prm[L.XHI] = (x0, x0 + lx) if ring else (x0 + r, x0 + lx - r)
    prm[L.X0], prm[L.CW], prm[L.CH] = x0, lx / nx, grid_height / nz
    prm[L.DZP], prm[L.DTS], prm[L.PERIOD] = profile_dz, sample_dt, lx
    iprm = np.zeros(L.N_IPRM, np.int64)
    iprm[[L.NX, L.NZ, L.NCOMP, L.RING, L.STATIC, L.CHECK, L.NPROF, L.M, L.WIN_LO, L.WIN_HI,
          L.PAIRS]] = (nx, nz, K, int(bool(ring)), int(bool(static_floor)), check,
                       profile_bins, tree_width(N), window[0], window[1], int(bool(pairs)))
    D = dividers_of(K, ring)
    slits = np.zeros((D, 2))
    slits[:, L.SLIT_H] = h
    slits[:, L.SLIT_HALF] = S / 2
    bounds = np.stack([lines[:-1], lines[:-1] + r, lines[1:] - r, lines[1:]], axis=1)
    k = np.arange(K)
    links = np.stack([k - 1, np.where(k < D, k, L.WALL)], axis=1).astype(np.int64)
    if ring:
        links[0, L.LINK_LO] = K - 1
    return prm, iprm, slits, bounds, links


def grid_cells(W, K, grid_height, cell_size):
    """Number of cells of the grid :func:`parameters` builds, as a float (it may be
    absurd before it is checked)."""
    lx = K * W
    return max(1.0, float(np.floor(lx / cell_size))) * max(2.0, float(np.floor(
        grid_height / cell_size)))


def lattice(n, x_lo, x_hi, r, rng):
    """n disc centres on a jittered square lattice of spacing 3r filling the strip
    x_lo <= x <= x_hi row by row from the floor up. Jitter of at most r/4 per axis keeps
    neighbours at least 2.5 r apart, so the state never overlaps."""
    d = 3.0 * r
    ncol = int(np.floor((x_hi - x_lo - d) / d)) + 1
    if ncol < 1:
        raise ValueError("the compartment is too narrow for the lattice of initial discs")
    k = np.arange(n)
    xs = x_lo + 0.5 * d + (k % ncol) * d
    zs = 1.5 * r + (k // ncol) * d
    jit = rng.uniform(-0.25 * r, 0.25 * r, size=(2, n))
    return xs + jit[0], zs + jit[1]


def allocate(N, n_initial, fixed, rng, T0):
    """A fresh state: discs on a lattice (``n_initial[k]`` of them in compartment k, in
    order), Gaussian velocities of temperature T0, filled cell lists; the event queue is
    empty (the caller predicts every disc). ``fixed`` is (prm, iprm, slits, bounds,
    links) of :func:`parameters`."""
    prm, iprm, slits, bounds, links = fixed
    r = prm[L.R]
    nx, nz = int(iprm[L.NX]), int(iprm[L.NZ])
    K = int(iprm[L.NCOMP])
    ring = bool(iprm[L.RING])
    xs, zs = [], []
    for k in range(K):
        xk, zk = lattice(int(n_initial[k]), bounds[k, L.FACE_LO], bounds[k, L.FACE_HI], r, rng)
        xs.append(xk)
        zs.append(zk)
    x, z = np.concatenate(xs), np.concatenate(zs)
    side = np.repeat(np.arange(K, dtype=np.int64), np.asarray(n_initial, np.int64))
    v = rng.normal(0.0, np.sqrt(T0), size=(2, N))
    ix = np.clip(((x - prm[L.X0]) / prm[L.CW]).astype(np.int64), 0, nx - 1)
    iz = np.clip((z / prm[L.CH]).astype(np.int64), 0, nz - 1)
    m = int(iprm[L.M])
    pairs = bool(iprm[L.PAIRS])
    want = shapes(N, m, nx * nz, int(iprm[L.NPROF]), K, ring, pairs)
    a = {k: np.zeros(shape, dtype_of(k)) for k, shape in want.items()}
    a.update(x=x.astype(float), z=z.astype(float), vx=v[0].copy(), vz=v[1].copy(),
             t_collided=np.full(N, -np.inf), side=side.astype(dtype_of("side")),
             cell=np.full(N, -1, dtype_of("cell")), cell_next=np.full(N, -1, dtype_of("cell_next")),
             cell_prev=np.full(N, -1, dtype_of("cell_prev")),
             cell_head=np.full(nx * nz, -1, dtype_of("cell_head")), next_time=np.full(m, np.inf),
             prm=prm, iprm=iprm, slits=slits, bounds=bounds, links=links,
             occupation=np.asarray(n_initial, np.int64).copy())
    c = iz * nx + ix
    head, nxt, prv = a["cell_head"], a["cell_next"], a["cell_prev"]
    for i in range(N):  # linked lists of the cells
        a["cell"][i] = c[i]
        nxt[i] = head[c[i]]
        if head[c[i]] >= 0:
            prv[head[c[i]]] = i
        head[c[i]] = i
    return state_type(ring)(**a)
