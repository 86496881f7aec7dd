"""The engine's state: one named tuple of arrays, its allocation and the seeded initial
state (plain numpy, no validation).

The kernels take the whole :class:`State` as one argument and read its arrays by name,
so no two arrays can be swapped at a call. Per disc i (length N unless said):

========================  ==========================================================
``x, z, vx, vz``          position and velocity, valid at the disc's own clock
``t_disc``                that clock: a disc is advanced only when it takes part in an
                          event (between events it flies on its parabola)
``t_collided``            time of its last pair collision (TC model; -inf before)
``version``               number of changes of its trajectory: a pair prediction made
                          against an older version of the partner is stale
``side``                  0 left compartment (or the column), 1 right
``in_slit``               1 while the centre is inside the slit channel |x| < r
``cell``                  its cell; ``cell_next``, ``cell_prev`` the doubly linked list
                          of that cell, whose first disc is ``cell_head[cell]``
``event_time, _kind,      its earliest physical event (kind from ``_layout.EV_*``; arg
_arg``                    the partner of a pair, the wall or edge hit, else -1) and
``partner_version``       the partner's version when it was predicted
``next_time, _kind,       its next event: the physical one or, if earlier, leaving its
_arg``                    cell (arg: the direction 0 -x, 1 +x, 2 -z, 3 +z).
                          ``next_time`` has the tournament tree's width m (a power of
                          two >= N), padded with inf
``tree``                  (2m,) tournament tree over ``next_time``: ``tree[1]`` is the
                          disc whose event comes next
``prm, iprm, clock,       parameters, time, ledgers and counters by named slot
ist, counts``             (``_layout``)
``slits``                 (dividers, 2): height and half opening of each divider's slit
                          (one divider at x = 0 in two-compartment mode, none in a column)
``prof``                  (2, bins, 3): per side and height bin, disc-samples, sum vx^2,
                          sum vz^2
``occ_time``              (N + 1,): time spent at each n_left
``crossed, reflected``    (dividers, 2, N + 1): crossings of a slit out of side d while
                          n_left = n, and the attempts a window turned back
========================  ==========================================================
"""

from collections import namedtuple

import numpy as np

from . import _layout as L

FIELDS = ("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side", "in_slit",
          "cell", "cell_next", "cell_prev", "cell_head",
          "event_time", "event_kind", "event_arg", "partner_version",
          "next_time", "next_kind", "next_arg", "tree",
          "prm", "iprm", "slits", "clock", "ist", "counts",
          "prof", "occ_time", "crossed", "reflected")

State = namedtuple("State", FIELDS)

FLOAT_FIELDS = frozenset(("x", "z", "vx", "vz", "t_disc", "t_collided", "event_time",
                          "next_time", "prm", "slits", "clock", "prof", "occ_time"))
"""Fields of dtype float64; all others are int64."""


def tree_width(N):
    """The tournament tree's width: the smallest power of two >= N."""
    m = 1
    while m < N:
        m *= 2
    return m


def shapes(N, m, cells, bins, dividers):
    """The shape of every field for N discs, tree width m, the cell count, the profile
    bins and the number of dividers."""
    disc = ("x", "z", "vx", "vz", "t_disc", "t_collided", "version", "side", "in_slit",
            "cell", "cell_next", "cell_prev", "event_time", "event_kind", "event_arg",
            "partner_version", "next_kind", "next_arg")
    out = {k: (N,) for k in disc}
    out.update(cell_head=(cells,), next_time=(m,), tree=(2 * m,), prm=(L.N_PRM,),
               iprm=(L.N_IPRM,), slits=(dividers, 2), clock=(L.N_CLOCK,), ist=(L.N_IST,),
               counts=(L.N_COUNTS,), prof=(2, bins, 3), occ_time=(N + 1,),
               crossed=(dividers, 2, N + 1), reflected=(dividers, 2, N + 1))
    return out


def bytes_needed(N, cells, bins, dividers):
    """Bytes of a state's arrays (all 8-byte entries)."""
    m = tree_width(N)
    return 8.0 * sum(float(np.prod(s, dtype=float))
                     for s in shapes(N, m, cells, bins, dividers).values())


def parameters(*, r, e, g, v_b, W, S, h, two, tc, v_elastic, static_floor, check,
               sample_dt, profile_dz, profile_bins, grid_height, cell_size, N, window):
    """The fixed parameter arrays (prm, iprm, slits) of a box: two compartments of width
    W (-W < x < W) or one column (0 < x < W), a cell grid from ``cell_size`` and
    ``grid_height``, the window ``(lo, hi)`` of n_left."""
    x0, lx = (-W, 2.0 * W) if two else (0.0, W)
    nx = max(1, int(lx / cell_size))
    nz = max(2, int(grid_height / cell_size))
    prm = np.zeros(L.N_PRM)
    prm[[L.R, L.E, L.G, L.VB, L.TC, L.VEL]] = r, e, g, v_b, tc, v_elastic
    prm[L.XLO], prm[L.XHI] = x0 + r, x0 + lx - r
    prm[L.X0], prm[L.CW], prm[L.CH] = x0, lx / nx, grid_height / nz
    prm[L.DZP], prm[L.DTS] = profile_dz, sample_dt
    iprm = np.zeros(L.N_IPRM, np.int64)
    iprm[[L.NX, L.NZ, L.MODE, L.STATIC, L.CHECK, L.NPROF, L.M, L.WIN_LO, L.WIN_HI]] = (
        nx, nz, L.MODE_TWO if two else L.MODE_COLUMN, int(bool(static_floor)), check,
        profile_bins, tree_width(N), window[0], window[1])
    slits = np.array([[h, S / 2]]) if two else np.zeros((0, 2))
    return prm, iprm, slits


def grid_cells(W, two, grid_height, cell_size):
    """Number of cells of the grid :func:`parameters` builds, as a float (it may be
    absurd before it is checked)."""
    lx = 2.0 * W if two else W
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


def allocate(N, n_left, prm, iprm, slits, rng, T0):
    """A fresh :class:`State`: discs on a lattice (n_left of them on the left), Gaussian
    velocities of temperature T0, filled cell lists; the event queue is empty (the
    caller predicts every disc)."""
    r = prm[L.R]
    nx, nz = int(iprm[L.NX]), int(iprm[L.NZ])
    if iprm[L.MODE] == L.MODE_COLUMN:
        x, z = lattice(N, prm[L.XLO], prm[L.XHI], r, rng)
        side = np.zeros(N, np.int64)
    else:
        xl, zl = lattice(n_left, prm[L.XLO], -r, r, rng)
        xr, zr = lattice(N - n_left, r, prm[L.XHI], r, rng)
        x = np.concatenate([xl, xr])
        z = np.concatenate([zl, zr])
        side = np.concatenate([np.zeros(n_left, np.int64), np.ones(N - n_left, np.int64)])
    v = rng.normal(0.0, np.sqrt(T0), size=(2, N))
    ix = np.clip(((x - prm[L.X0]) / prm[L.CW]).astype(np.int64), 0, nx - 1)
    iz = np.clip((z / prm[L.CH]).astype(np.int64), 0, nz - 1)
    m = int(iprm[L.M])
    dividers = slits.shape[0]
    a = dict(
        x=x.astype(float), z=z.astype(float), vx=v[0].copy(), vz=v[1].copy(),
        t_disc=np.zeros(N), t_collided=np.full(N, -np.inf), version=np.zeros(N, np.int64),
        side=side, in_slit=np.zeros(N, np.int64), cell=np.full(N, -1, np.int64),
        cell_next=np.full(N, -1, np.int64), cell_prev=np.full(N, -1, np.int64),
        cell_head=np.full(nx * nz, -1, np.int64),
        event_time=np.zeros(N), event_kind=np.zeros(N, np.int64),
        event_arg=np.zeros(N, np.int64), partner_version=np.zeros(N, np.int64),
        next_time=np.full(m, np.inf), next_kind=np.zeros(N, np.int64),
        next_arg=np.zeros(N, np.int64), tree=np.zeros(2 * m, np.int64),
        prm=prm, iprm=iprm, slits=slits, clock=np.zeros(L.N_CLOCK),
        ist=np.zeros(L.N_IST, np.int64), counts=np.zeros(L.N_COUNTS, np.int64),
        prof=np.zeros((2, int(iprm[L.NPROF]), 3)), occ_time=np.zeros(N + 1),
        crossed=np.zeros((dividers, 2, N + 1), np.int64),
        reflected=np.zeros((dividers, 2, N + 1), np.int64),
    )
    c = iz * nx + ix
    head, nxt, prv = a["cell_head"], a["cell_next"], a["cell_prev"]
    for i in range(N):  # linked lists of the cells
        a["cell"][i] = c[i]
        nxt[i] = head[c[i]]
        if head[c[i]] >= 0:
            prv[head[c[i]]] = i
        head[c[i]] = i
    a["ist"][L.N_LEFT] = n_left
    return State(**a)
