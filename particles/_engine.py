"""The event loop (numba kernels on one :class:`particles._state.State`, no validation).

A disc's position and velocity are valid at its own clock ``t_disc`` (discs are advanced
only when they take part in an event); ``version`` counts changes of its trajectory, so
a scheduled pair event whose partner's version moved on is stale (lazy invalidation);
``side`` (the compartment) and ``in_slit`` (inside a slit channel |x - x_d| < r) are
kept as discrete flags, never re-derived from round-off positions.

Each disc keeps only its earliest physical event (``event_*``) and, combined with
leaving its cell, its next event (``next_*``); a tournament tree over the discs gives
the global next event. On entering a cell a disc scans only the three newly adjacent
cells. Cells of width >= 2r and height >= 2r bound the pair search to 3 x 3 cells; the
top row is open upwards.

Geometry of a divider d at x = x_d as the region barred to disc CENTRES: the rectangles
|x - x_d| < r, z < h_d - S/2 and |x - x_d| < r, z > h_d + S/2. A centre meets their
vertical faces at x = x_d -+ r (bounce unless |z - h_d| < S/2, then it enters the
channel) and, inside the channel, their horizontal ends z = h_d -+ S/2 (the slit edges,
a vz bounce). So a centre crosses x = x_d exactly when |z - h_d| < S/2: the effusion
opening is S itself. A disc in compartment k meets only the two boundaries of k (a side
wall or a divider face each, ``bounds`` and ``links``), so K compartments cost a disc
what two did.

Ring: the K-th divider sits at the ends of the period (x_lo = x0 and x_hi = x0 + period
are one line); a disc crossing it is carried to the other end, and discs near the two
ends see each other through the seam (the pair search wraps, collisions use the nearest
image). No disc reaches the seam except through that slit, so cell crossings never wrap.
A ring's state is a ``RingState``: :func:`is_ring` is a compile-time constant, and the
kernels of a row contain none of this.

Window (two compartments): a crossing that would take n_left (compartment 0) outside
``[WIN_LO, WIN_HI]`` is reflected instead: the disc's vx is reversed at x = x_d inside
the channel, as if a mirror closed the slit for that one passage. Speeds are unchanged,
so the kinetic energy is exact; the horizontal impulse -2 vx is booked in
``clock[SLIT_IMPULSE_X]``. With the full window [0, N] no crossing is ever reflected.

Speed: the kernels allocate nothing, so they are compiled without numba's reference
counting (``_nrt=False``; otherwise every array handed to a helper costs atomic
incref/decref pairs, which made the loop ~1.7x slower) and the helpers, the event
handlers included, are inlined into ``run``. The two decisions that are coin flips to
the branch predictor, which side wins a match in the event tree and whether a neighbour
approaches, are taken without branching (cmov / select); mispredicted, they cost more
than the arithmetic they skipped.
"""

import math

from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic, overload
import numpy as np

from ._events import INF, fall_time, line_time, pair_time, rise_time
from ._layout import (
    C_CUT,
    C_ENTRY,
    C_GRAZE,
    C_REFLECT,
    C_STALE,
    C_TC,
    CH,
    CHECK,
    COLL_LOSS,
    CW,
    DTS,
    DZP,
    EDGE_IMPULSE,
    EV_CELL,
    EV_CROSS,
    EV_DIVIDER,
    EV_EDGE,
    EV_EXIT,
    EV_FLOOR,
    EV_PAIR,
    EV_WALL,
    FACE_HI,
    FACE_LO,
    FILL,
    FLOOR_ENERGY,
    FLOOR_IMPULSE,
    LAST_I,
    LAST_J,
    LAST_KIND,
    LINE_HI,
    LINE_LO,
    LINK_HI,
    LINK_LO,
    MAX_OVERLAP,
    NCOMP,
    NPROF,
    NX,
    NZ,
    PAIRS,
    PERIOD,
    PROF_SAMPLES,
    SAMPLE_K,
    SLIT_H,
    SLIT_HALF,
    SLIT_IMPULSE_X,
    STALE_ROW,
    STATIC,
    TC,
    TM_COUNT,
    TM_HANDLE,
    TM_LOOP,
    TM_PREDICT,
    TM_QUEUE,
    TM_REPREDICT,
    TM_REPREDICTIONS,
    TM_WASTED,
    VB,
    VEL,
    VIOLATIONS,
    WALL_IMPULSE_X,
    WIN_HI,
    WIN_LO,
    X0,
    XHI,
    XLO,
    E,
    G,
    M,
    R,
    T,
)
from ._state import RingState

_FAST = dict(cache=True, error_model="numpy", _nrt=False)
CHECK_TOL = 1e-9  # test modes: overlaps and wall offsets beyond this many r are violations
_INLINE = dict(_FAST, inline="always")


def is_ring(s):
    """Whether ``s`` is the state of a ring (in the kernels: a compile-time constant)."""
    return isinstance(s, RingState)


# not inline="always" at numba's level (numba 0.68 then lost the caller's array writes
# in collide); LLVM inlines the constant anyway
@overload(is_ring)
def _is_ring_typed(s):
    ring = getattr(s, "instance_class", None) is RingState
    return lambda s: ring


# ------------------------------------------------------------------ discs and cells
@njit(**_INLINE)
def advance(s, i, t):
    """Move disc i along its parabola to time t (changes representation, not path)."""
    dt = t - s.t_disc[i]
    if dt != 0.0:
        g = s.prm[G]
        s.x[i] += s.vx[i] * dt
        s.z[i] += (s.vz[i] - 0.5 * g * dt) * dt
        s.vz[i] -= g * dt
        s.t_disc[i] = t


@njit(**_INLINE)
def position(s, i, t):
    """Position and vertical velocity of disc i at time t, without moving it."""
    dt = t - s.t_disc[i]
    g = s.prm[G]
    return s.x[i] + s.vx[i] * dt, s.z[i] + (s.vz[i] - 0.5 * g * dt) * dt, s.vz[i] - g * dt


@njit(**_INLINE)
def nearest_image(s, dx):
    """dx of two discs, through the seam where that is shorter (a ring; else dx)."""
    if is_ring(s):
        p = s.prm[PERIOD]
        if dx > 0.5 * p:
            dx -= p
        elif dx < -0.5 * p:
            dx += p
    return dx


@njit(**_INLINE)
def cell_insert(s, i, c):
    s.cell[i] = c
    s.cell_prev[i] = -1
    s.cell_next[i] = s.cell_head[c]
    if s.cell_head[c] >= 0:
        s.cell_prev[s.cell_head[c]] = i
    s.cell_head[c] = i


@njit(**_INLINE)
def cell_remove(s, i):
    c = s.cell[i]
    if s.cell_prev[i] >= 0:
        s.cell_next[s.cell_prev[i]] = s.cell_next[i]
    else:
        s.cell_head[c] = s.cell_next[i]
    if s.cell_next[i] >= 0:
        s.cell_prev[s.cell_next[i]] = s.cell_prev[i]


# ----------------------------------------------------------------- tournament tree
@njit(**_FAST)
def tree_build(tree, et):
    """Tournament tree over the next-event times et (length m, a power of two; slots
    beyond the discs hold inf): tree[m + k] = k, and tree[k] is the earlier of its
    children (the left one on ties), so tree[1] is the next event."""
    m = et.shape[0]
    for k in range(m):
        tree[m + k] = k
    for k in range(m - 1, 0, -1):
        a = tree[2 * k]
        b = tree[2 * k + 1]
        tree[k] = a if et[a] <= et[b] else b


@njit(**_INLINE)
def tree_update(tree, et, i, m):
    """Disc i has a new time et[i]: replay the matches on its path to the root, as
    tree_build would. The winner rides along in registers and is chosen without a
    branch: which side wins is a coin flip to the branch predictor, and a mispredicted
    branch on each of the log2(m) levels cost more than the rest of the update."""
    k = m + i
    wi = i
    wt = et[i]
    while k > 1:
        sib = tree[k ^ 1]
        st = et[sib]
        # the sibling wins if earlier, or on a tie when it is the left child
        take = (st < wt) | ((st == wt) & ((k & 1) == 1))
        wi = wi ^ ((wi ^ sib) & -np.int64(take))
        wt = min(st, wt)
        k >>= 1
        tree[k] = wi


# --------------------------------------------------------------------- prediction
@njit(**_INLINE)
def scan_cell(s, i, t, c, xi, zi, vxi, vzi, best, partner):
    """The earliest collision of disc i (at time t, at xi, zi with vxi, vzi) with the
    discs of cell c, if earlier than ``best``: (dt, partner)."""
    x, z, vx, vz, tl, nxt = s.x, s.z, s.vx, s.vz, s.t_disc, s.cell_next
    g = s.prm[G]
    sigma2 = 4.0 * s.prm[R] * s.prm[R]
    k = s.cell_head[c]
    while k >= 0:
        if k != i:
            dtk = t - tl[k]
            dx = x[k] + vx[k] * dtk - xi
            dz = z[k] + (vz[k] - 0.5 * g * dtk) * dtk - zi
            dt = pair_time(dx, dz, vx[k] - vxi, vz[k] - g * dtk - vzi, sigma2)
            if dt < best:
                best, partner = dt, k
        k = nxt[k]
    return best, partner


@njit(**_INLINE)
def scan_ring(s, i, t, jx0, jx1, jz0, jz1):
    """:func:`scan_pairs` in a ring: the columns wrap through the seam, where a
    neighbour is seen at its image (disc i shifted by the period instead)."""
    nx = s.iprm[NX]
    xi = s.x[i]
    zi = s.z[i]
    vxi = s.vx[i]
    vzi = s.vz[i]
    best = INF
    partner = -1
    p = s.prm[PERIOD]
    for jz in range(max(jz0, 0), min(jz1, s.iprm[NZ])):
        for jx in range(jx0, jx1):
            if jx < 0:
                best, partner = scan_cell(s, i, t, jz * nx + jx + nx, xi + p, zi, vxi,
                                          vzi, best, partner)
            elif jx >= nx:
                best, partner = scan_cell(s, i, t, jz * nx + jx - nx, xi - p, zi, vxi,
                                          vzi, best, partner)
            else:
                best, partner = scan_cell(s, i, t, jz * nx + jx, xi, zi, vxi, vzi,
                                          best, partner)
    return best, partner


@njit(**_INLINE)
def scan_pairs(s, i, t, jx0, jx1, jz0, jz1):
    """Earliest collision of disc i (at time t) with the discs of cells
    jx0 <= jx < jx1, jz0 <= jz < jz1 (clipped to the grid; wrapped in a ring):
    (dt, partner). The row keeps its own loop: written through :func:`scan_cell` it
    cost about 3 % more instructions per pair collision (cachegrind)."""
    if is_ring(s):
        return scan_ring(s, i, t, jx0, jx1, jz0, jz1)
    x, z, vx, vz, tl, nxt = s.x, s.z, s.vx, s.vz, s.t_disc, s.cell_next
    g = s.prm[G]
    nx = s.iprm[NX]
    sigma2 = 4.0 * s.prm[R] * s.prm[R]
    xi = x[i]
    zi = z[i]
    vxi = vx[i]
    vzi = vz[i]
    best = INF
    partner = -1
    for jz in range(max(jz0, 0), min(jz1, s.iprm[NZ])):
        for jx in range(max(jx0, 0), min(jx1, nx)):
            k = s.cell_head[jz * nx + jx]
            while k >= 0:
                if k != i:
                    dtk = t - tl[k]
                    dx = x[k] + vx[k] * dtk - xi
                    dz = z[k] + (vz[k] - 0.5 * g * dtk) * dtk - zi
                    dt = pair_time(dx, dz, vx[k] - vxi, vz[k] - g * dtk - vzi, sigma2)
                    if dt < best:
                        best, partner = dt, k
                k = nxt[k]
    return best, partner


@njit(**_INLINE)
def cell_exit(s, i):
    """Time until disc i leaves its cell, and the direction (0 -x, 1 +x, 2 -z, 3 +z)."""
    g = s.prm[G]
    nx = s.iprm[NX]
    ix = s.cell[i] % nx
    iz = s.cell[i] // nx
    cw = s.prm[CW]
    ch = s.prm[CH]
    xi = s.x[i]
    vxi = s.vx[i]
    best = INF
    d = -1
    if vxi > 0.0 and ix < nx - 1:
        best, d = line_time(s.prm[X0] + (ix + 1) * cw - xi, vxi), 1
    elif vxi < 0.0 and ix > 0:
        best, d = line_time(xi - (s.prm[X0] + ix * cw), -vxi), 0
    if iz > 0:
        dt = fall_time(s.z[i] - iz * ch, s.vz[i], g)
        if dt < best:
            best, d = dt, 2
    if iz < s.iprm[NZ] - 1:  # the top row is open upwards
        dt = rise_time((iz + 1) * ch - s.z[i], s.vz[i], g)
        if dt < best:
            best, d = dt, 3
    return best, d


@njit(**_INLINE)
def schedule(s, i, t):
    """Next event of i: its earliest physical event or leaving its cell."""
    dt, d = cell_exit(s, i)
    if t + dt < s.event_time[i]:
        s.next_time[i], s.next_kind[i], s.next_arg[i] = t + dt, EV_CELL, d
    else:
        s.next_time[i], s.next_kind[i], s.next_arg[i] = (s.event_time[i], s.event_kind[i],
                                                         s.event_arg[i])


@njit(**_INLINE)
def predict(s, i, t):
    """Earliest event of disc i (already advanced to t) against the two boundaries of
    its compartment (side walls, divider faces, a slit channel), the discs of the 3 x 3
    neighbouring cells, and its cell boundary."""
    prm = s.prm
    r = prm[R]
    g = prm[G]
    xi = s.x[i]
    zi = s.z[i]
    vxi = s.vx[i]
    vzi = s.vz[i]
    k = s.side[i]
    best = fall_time(zi - r, vzi, g)  # the floor always comes
    kind = EV_FLOOR
    partner = -1
    chan = s.in_slit[i]
    if chan > 0:  # inside the channel of divider d: its edges, the crossing, the exit
        d = chan - 1
        h = s.slits[d, SLIT_H]
        half = s.slits[d, SLIT_HALF]
        dt = fall_time(zi - (h - half), vzi, g)
        if dt < best:
            best, kind, partner = dt, EV_EDGE, 0
        dt = rise_time(h + half - zi, vzi, g)
        if dt < best:
            best, kind, partner = dt, EV_EDGE, 1
        # signed distance from the divider's line into the own compartment: round-off
        # on the wrong side of a line means "now"
        if s.links[k, LINK_HI] == d:
            xs = s.bounds[k, LINE_HI] - xi
            toward = vxi > 0.0
            away = vxi < 0.0
        else:
            xs = xi - s.bounds[k, LINE_LO]
            toward = vxi < 0.0
            away = vxi > 0.0
        if toward:
            dt = line_time(xs, abs(vxi))
            if dt < best:
                best, kind, partner = dt, EV_CROSS, -1
        elif away:
            dt = line_time(r - xs, abs(vxi))
            if dt < best:
                best, kind, partner = dt, EV_EXIT, -1
    elif vxi > 0.0:  # the face at the high-x boundary: a side wall or a divider
        dt = line_time(s.bounds[k, FACE_HI] - xi, vxi)
        if dt < best:
            best, kind, partner = dt, EV_WALL if s.links[k, LINK_HI] < 0 else EV_DIVIDER, 1
    elif vxi < 0.0:
        dt = line_time(xi - s.bounds[k, FACE_LO], -vxi)
        if dt < best:
            best, kind, partner = dt, EV_WALL if s.links[k, LINK_LO] < 0 else EV_DIVIDER, 0
    nx = s.iprm[NX]
    ix = s.cell[i] % nx
    iz = s.cell[i] // nx
    dt, kp = scan_pairs(s, i, t, ix - 1, ix + 2, iz - 1, iz + 2)
    if dt < best:
        best, kind, partner = dt, EV_PAIR, kp
    s.event_time[i], s.event_kind[i], s.event_arg[i] = t + best, kind, partner
    s.partner_version[i] = s.version[partner] if kind == EV_PAIR else 0
    schedule(s, i, t)


@njit(**_INLINE)
def predict_after_cell(s, i, t, d):
    """Disc i just entered a new cell moving in direction d: its earlier predictions
    still stand (any disc that changed course since has re-predicted against it), so
    only the strip of three cells that became adjacent needs scanning."""
    nx = s.iprm[NX]
    ix = s.cell[i] % nx
    iz = s.cell[i] // nx
    if d == 0:
        dt, k = scan_pairs(s, i, t, ix - 1, ix, iz - 1, iz + 2)
    elif d == 1:
        dt, k = scan_pairs(s, i, t, ix + 1, ix + 2, iz - 1, iz + 2)
    elif d == 2:
        dt, k = scan_pairs(s, i, t, ix - 1, ix + 2, iz - 1, iz)
    else:
        dt, k = scan_pairs(s, i, t, ix - 1, ix + 2, iz + 1, iz + 2)
    if t + dt < s.event_time[i]:
        s.event_time[i], s.event_kind[i], s.event_arg[i] = t + dt, EV_PAIR, k
        s.partner_version[i] = s.version[k]
    schedule(s, i, t)


@njit(**_FAST)
def predict_all(s, t):
    """Bring every disc to time t, predict its next event and build the tree."""
    for i in range(s.x.shape[0]):
        advance(s, i, t)
    for i in range(s.x.shape[0]):
        predict(s, i, t)
    tree_build(s.tree, s.next_time)


# ----------------------------------------------------------------- event handlers
@njit(**_INLINE)
def collide(s, i, j, t):
    """Smooth inelastic hard-disc collision of i and j (both at time t). Elastic instead
    if either collided less than tc ago (TC model) or the normal speed is below
    v_elastic (cut-off): both guard against inelastic collapse."""
    x, z, vx, vz, lastc, prm = s.x, s.z, s.vx, s.vz, s.t_collided, s.prm
    dx = nearest_image(s, x[j] - x[i])
    dz = z[j] - z[i]
    inv = 1.0 / math.sqrt(dx * dx + dz * dz)
    nxx = dx * inv
    nzz = dz * inv
    vn = (vx[j] - vx[i]) * nxx + (vz[j] - vz[i]) * nzz
    if vn >= 0.0:  # round-off grazing contact: nothing to do
        s.counts[C_GRAZE] += 1
        return
    e = prm[E]
    if e < 1.0:
        if t - lastc[i] < prm[TC] or t - lastc[j] < prm[TC]:
            e = 1.0
            s.counts[C_TC] += 1
        elif -vn < prm[VEL]:
            e = 1.0
            s.counts[C_CUT] += 1
    p = 0.5 * (1.0 + e) * vn  # impulse on i along n (unit masses, reduced mass 1/2)
    vx[i] += p * nxx
    vz[i] += p * nzz
    vx[j] -= p * nxx
    vz[j] -= p * nzz
    s.clock[COLL_LOSS] += 0.25 * (1.0 - e * e) * vn * vn
    lastc[i] = t
    lastc[j] = t


@njit(**_INLINE)
def on_pair(s, i, j, t):
    """A pair event: stale if j changed course since it was predicted (False), else a
    collision (True), after which the loop predicts both discs afresh."""
    if s.version[j] != s.partner_version[i]:
        s.counts[C_STALE] += 1
        s.ist[LAST_KIND] = -1
        return False
    advance(s, j, t)
    collide(s, i, j, t)
    s.counts[EV_PAIR] += 1
    s.version[i] += 1
    s.version[j] += 1
    s.ist[LAST_J] = j
    return True


@njit(**_INLINE)
def on_floor(s, i):
    """The floor at z = r: sawtooth v_z' = 2 v_b - v_z, or elastic if static."""
    s.z[i] = s.prm[R]
    vold = s.vz[i]
    s.vz[i] = -vold if s.iprm[STATIC] == 1 else 2.0 * s.prm[VB] - vold
    s.clock[FLOOR_IMPULSE] += s.vz[i] - vold
    s.clock[FLOOR_ENERGY] += 0.5 * (s.vz[i] * s.vz[i] - vold * vold)
    s.version[i] += 1
    s.counts[EV_FLOOR] += 1


@njit(**_INLINE)
def on_wall(s, i, j):
    """Elastic side wall j of the disc's compartment (0 at its low x, 1 at its high x)."""
    s.x[i] = s.bounds[s.side[i], FACE_HI if j == 1 else FACE_LO]
    s.clock[WALL_IMPULSE_X] -= 2.0 * s.vx[i]
    s.vx[i] = -s.vx[i]
    s.version[i] += 1
    s.counts[EV_WALL] += 1


@njit(**_INLINE)
def on_divider(s, i, j):
    """The face of the divider at side j of the disc's compartment (0 low x, 1 high x):
    into the slit channel through its mouth, else an elastic bounce."""
    k = s.side[i]
    if j == 1:
        s.x[i] = s.bounds[k, FACE_HI]
        d = s.links[k, LINK_HI]
    else:
        s.x[i] = s.bounds[k, FACE_LO]
        d = s.links[k, LINK_LO]
    if abs(s.z[i] - s.slits[d, SLIT_H]) < s.slits[d, SLIT_HALF]:
        s.in_slit[i] = d + 1  # through the slit mouth: path unchanged
        s.counts[C_ENTRY] += 1
    else:
        s.clock[WALL_IMPULSE_X] -= 2.0 * s.vx[i]
        s.vx[i] = -s.vx[i]
        s.version[i] += 1
        s.counts[EV_DIVIDER] += 1


@njit(**_INLINE)
def on_edge(s, i, j):
    """Slit edge j (0 lower, 1 upper) inside the channel: a vz bounce."""
    d = s.in_slit[i] - 1
    h = s.slits[d, SLIT_H]
    half = s.slits[d, SLIT_HALF]
    s.z[i] = h + half if j == 1 else h - half
    s.clock[EDGE_IMPULSE] -= 2.0 * s.vz[i]  # the slit edges carry a little weight
    s.vz[i] = -s.vz[i]
    s.version[i] += 1
    s.counts[EV_EDGE] += 1


@njit(**_INLINE)
def book_occupations(s, k, t):
    """Add the time since compartment k's occupation last changed to its occupation
    time, and, with the pair-resolved tables, that of the dividers at its two ends."""
    s.occ_time[k, s.occupation[k]] += t - s.t_changed[k]
    s.t_changed[k] = t
    if s.iprm[PAIRS] == 1:
        for e in (s.links[k, LINK_LO], s.links[k, LINK_HI]):
            if e >= 0:
                a = e
                b = e + 1 if e + 1 < s.iprm[NCOMP] else 0
                s.pair_time[e, s.occupation[a], s.occupation[b]] += t - s.t_pair[e]
                s.t_pair[e] = t


@njit(**_INLINE)
def on_cross(s, i, t):
    """The centre reaches the line x = x_d of its channel's divider d: it changes
    compartment, unless that would take n_left (compartment 0) out of the window, in
    which case it is reflected (vx reversed) and stays. Either is an attempt, booked at
    the emitting compartment's occupation (and, with the pair tables, the receiver's)."""
    d = s.in_slit[i] - 1
    k = s.side[i]
    high = s.links[k, LINK_HI] == d  # the divider is at k's high-x end: k is its low side
    if high:
        s.x[i] = s.bounds[k, LINE_HI]
        k2 = d + 1 if d + 1 < s.iprm[NCOMP] else 0
        way = 0
    else:
        s.x[i] = s.bounds[k, LINE_LO]
        k2 = d
        way = 1
    occ = s.occupation
    n0 = occ[0]
    to = n0 - 1 if k == 0 else (n0 + 1 if k2 == 0 else n0)
    if to < s.iprm[WIN_LO] or to > s.iprm[WIN_HI]:
        s.reflected[d, way, occ[k]] += 1
        s.clock[SLIT_IMPULSE_X] -= 2.0 * s.vx[i]
        s.vx[i] = -s.vx[i]
        s.version[i] += 1
        s.counts[C_REFLECT] += 1
        return
    book_occupations(s, k, t)
    book_occupations(s, k2, t)
    s.crossed[d, way, occ[k]] += 1
    if s.iprm[PAIRS] == 1:
        s.pair_crossed[d, way, occ[d], occ[k2 if high else k]] += 1
    occ[k] -= 1
    occ[k2] += 1
    s.side[i] = k2
    if is_ring(s):  # through the seam: the disc reappears at the period's other end
        xn = s.bounds[k2, LINE_LO] if high else s.bounds[k2, LINE_HI]
        if xn != s.x[i]:
            s.x[i] = xn
            nx = s.iprm[NX]
            c = s.cell[i]
            cell_remove(s, i)
            cell_insert(s, i, c + (1 - nx if high else nx - 1))
    dzs = abs(s.z[i] - s.slits[d, SLIT_H])
    if dzs > s.max_offset[d]:
        s.max_offset[d] = dzs
    s.counts[EV_CROSS] += 1


@njit(**_INLINE)
def on_exit(s, i):
    """The centre leaves the channel at x = x_d -+ r into its own compartment: path
    unchanged."""
    k = s.side[i]
    d = s.in_slit[i] - 1
    s.x[i] = s.bounds[k, FACE_HI] if s.links[k, LINK_HI] == d else s.bounds[k, FACE_LO]
    s.in_slit[i] = 0
    s.counts[EV_EXIT] += 1


@njit(**_INLINE)
def on_cell(s, i, d):
    """Disc i moves into the neighbouring cell in direction d (0 -x, 1 +x, 2 -z, 3 +z)."""
    c = s.cell[i]
    cell_remove(s, i)
    if d == 0:
        c -= 1
    elif d == 1:
        c += 1
    elif d == 2:
        c -= s.iprm[NX]
    else:
        c += s.iprm[NX]
    cell_insert(s, i, c)
    s.counts[EV_CELL] += 1


# ------------------------------------------------------------ samples and checks
@njit(**_FAST)
def sample(s, ts, eps_t, eps_n):
    """Record the occupations at ts (the rows of ``eps_t``, ``eps_n``) and add a
    snapshot of every disc to the (compartment, z) histograms."""
    ist = s.ist
    K = s.iprm[NCOMP]
    if K > 1:
        f = ist[FILL]
        eps_t[f] = ts
        for k in range(K):
            eps_n[f, k] = s.occupation[k]
        ist[FILL] = f + 1
    nprof = s.iprm[NPROF]
    if nprof > 0:
        g = s.prm[G]
        dzp = s.prm[DZP]
        for k in range(s.x.shape[0]):
            dt = ts - s.t_disc[k]
            zk = s.z[k] + (s.vz[k] - 0.5 * g * dt) * dt
            b = int(zk / dzp)
            if b < nprof:
                vzk = s.vz[k] - g * dt
                sd = s.side[k]
                s.prof[sd, b, 0] += 1.0
                s.prof[sd, b, 1] += s.vx[k] * s.vx[k]
                s.prof[sd, b, 2] += vzk * vzk
        ist[PROF_SAMPLES] += 1


@njit(**_INLINE)
def sample_until(s, tcut, eps_t, eps_n):
    """Take the samples due at or before tcut (disc states are valid up to it); False
    if the sample buffer filled first."""
    dts = s.prm[DTS]
    while dts > 0.0 and s.ist[SAMPLE_K] * dts <= tcut:
        if s.ist[FILL] >= eps_t.shape[0]:
            return False
        sample(s, s.ist[SAMPLE_K] * dts, eps_t, eps_n)
        s.ist[SAMPLE_K] += 1
    return True


@njit(**_FAST)
def check_disc(s, i, t):
    """Test-mode invariant for disc i at time t: no overlap with any other disc (exact,
    against all of them), inside the box and its own compartment, outside the dividers
    unless in a slit channel, consistent side / channel / cell flags."""
    prm = s.prm
    r = prm[R]
    tol = CHECK_TOL * r
    xi, zi, _ = position(s, i, t)
    bad = 0
    sigma2 = 4.0 * r * r
    for k in range(s.x.shape[0]):
        if k != i:
            xk, zk, _ = position(s, k, t)
            d2 = nearest_image(s, xk - xi) ** 2 + (zk - zi) ** 2
            if d2 < sigma2:
                ov = 2.0 * r - math.sqrt(d2)
                if ov > s.clock[MAX_OVERLAP]:
                    s.clock[MAX_OVERLAP] = ov
                if ov > tol:
                    bad += 1
    if zi < r - tol or xi < prm[XLO] - tol or xi > prm[XHI] + tol:
        bad += 1
    if s.iprm[NCOMP] > 1:
        k = s.side[i]
        chan = s.in_slit[i]
        if chan > 0:  # within r of its divider's line, on its own side, inside the slit
            d = chan - 1
            if s.links[k, LINK_HI] == d:
                off = s.bounds[k, LINE_HI] - xi
            elif s.links[k, LINK_LO] == d:
                off = xi - s.bounds[k, LINE_LO]
            else:
                off = -INF  # the channel of a divider that does not bound its compartment
            if off < -tol or off > r + tol or abs(zi - s.slits[d, SLIT_H]) > s.slits[d, SLIT_HALF] + tol:
                bad += 1
        elif xi < s.bounds[k, FACE_LO] - tol or xi > s.bounds[k, FACE_HI] + tol:
            bad += 1
    nx = s.iprm[NX]
    ix = s.cell[i] % nx
    iz = s.cell[i] // nx
    x0 = prm[X0] + ix * prm[CW]
    if xi < x0 - tol or xi > x0 + prm[CW] + tol or zi < iz * prm[CH] - tol:
        bad += 1
    if iz < s.iprm[NZ] - 1 and zi > (iz + 1) * prm[CH] + tol:
        bad += 1
    s.ist[VIOLATIONS] += bad


@njit(**_INLINE)
def check_after(s, i, t):
    """Test modes: the discs of the event (1) or all discs (2) against everything."""
    if s.iprm[CHECK] == 1:
        check_disc(s, i, t)
        if s.ist[LAST_J] >= 0:
            check_disc(s, s.ist[LAST_J], t)
    else:
        for k in range(s.x.shape[0]):
            check_disc(s, k, t)


@njit(**_FAST)
def book_all(s):
    """Bring every occupation time (and pair table) up to the current time."""
    for k in range(s.iprm[NCOMP]):
        book_occupations(s, k, s.clock[T])


# ---------------------------------------------------------------------- the loop
@intrinsic
def cycles(typingctx):
    """The CPU's cycle counter (``llvm.readcyclecounter``; rdtsc on x86), read by the
    profiled loop only."""
    def codegen(context, builder, signature, args):
        fn = cgutils.get_or_insert_function(builder.module,
                                            ir.FunctionType(ir.IntType(64), []),
                                            "llvm.readcyclecounter")
        return builder.call(fn, [])
    return types.int64(), codegen


@njit(**_INLINE)
def handle(s, kind, i, j, te):
    """Carry out event ``kind`` of disc i (already advanced to te; j its argument);
    True for a pair collision (not a stale pop): its partner j must be predicted too."""
    if kind == EV_PAIR:
        return on_pair(s, i, j, te)
    if kind == EV_FLOOR:
        on_floor(s, i)
    elif kind == EV_WALL:
        on_wall(s, i, j)
    elif kind == EV_DIVIDER:
        on_divider(s, i, j)
    elif kind == EV_EDGE:
        on_edge(s, i, j)
    elif kind == EV_CROSS:
        on_cross(s, i, te)
    elif kind == EV_EXIT:
        on_exit(s, i)
    else:
        on_cell(s, i, j)
    return False


@njit(**_FAST)
def run(s, eps_t, eps_n, until, timing):
    """Process events until one of the :class:`particles._state.Stop` conditions
    ``until``: time t_end, pair_target pair collisions in total, max_events events, or a
    slit crossing that leaves compartment ``k`` holding <= n_lo or >= n_hi discs
    (n_lo >= N: stop at any crossing).
    Returns 0 (t_end reached), 1 (pair target), 2 (event budget), 3 (sample buffer
    ``eps_t``/``eps_n`` full: drain it and call again) or 4 (occupation bound).

    ``timing`` is None, or an int64 array of ``_layout.N_TIMING`` slots to which the
    cycle counts of each phase are added (the ``_layout.TM_*`` slots): numba compiles
    the two cases apart and removes every timing branch from the first."""
    t_end, pair_target, max_events = until.t_end, until.pair_target, until.max_events
    stop_k, n_lo, n_hi = until.k, until.n_lo, until.n_hi
    ist = s.ist
    clock = s.clock
    m = s.iprm[M]
    check = s.iprm[CHECK]
    n_ev = 0
    status = 0
    c_end = 0
    if timing is not None:
        c_end = cycles()
    while True:
        i = s.tree[1]
        te = s.next_time[i]
        stop = te > t_end
        if not sample_until(s, t_end if stop else te, eps_t, eps_n):
            status = 3
            break
        if stop:
            clock[T] = t_end
            status = 0
            break
        clock[T] = te
        kind = s.next_kind[i]
        j = s.next_arg[i]
        ist[LAST_I] = i
        ist[LAST_J] = -1
        ist[LAST_KIND] = kind
        c0 = 0
        if timing is not None:
            c0 = cycles()
            timing[TM_LOOP] += c0 - c_end
        advance(s, i, te)
        if timing is not None:  # the partner's pending event, before on_pair changes it
            wasted = not (s.event_kind[j] == EV_PAIR and s.event_arg[j] == i
                          and s.event_time[j] == te) if kind == EV_PAIR else False
        collided = handle(s, kind, i, j, te)
        c1 = 0
        if timing is not None:
            c1 = cycles()
            row = kind if collided or kind != EV_PAIR else STALE_ROW
            timing[TM_HANDLE + row] += c1 - c0
            timing[TM_COUNT + row] += 1
        if collided:
            predict(s, j, te)
            if timing is not None:
                c2 = cycles()
                timing[TM_REPREDICT] += c2 - c1
                timing[TM_REPREDICTIONS] += 1
                timing[TM_WASTED] += int(wasted)
                c1 = c2
            tree_update(s.tree, s.next_time, j, m)
            if timing is not None:
                c2 = cycles()
                timing[TM_QUEUE] += c2 - c1
                c1 = c2
        if kind == EV_CELL:
            predict_after_cell(s, i, te, j)
        else:
            predict(s, i, te)
        if timing is not None:
            c2 = cycles()
            timing[TM_PREDICT + row] += c2 - c1
            c1 = c2
        tree_update(s.tree, s.next_time, i, m)
        if timing is not None:
            c_end = cycles()
            timing[TM_QUEUE] += c_end - c1
        if check > 0:
            check_after(s, i, te)
        n_ev += 1
        if kind == EV_CROSS and (s.occupation[stop_k] <= n_lo or s.occupation[stop_k] >= n_hi):
            status = 4
            break
        if s.counts[EV_PAIR] >= pair_target:
            status = 1
            break
        if n_ev >= max_events:
            status = 2
            break
    for k in range(s.iprm[NCOMP]):
        book_occupations(s, k, clock[T])
    return status
