"""The event loop (numba kernels on plain arrays, no validation).

State of disc i: position (x, z), velocity (vx, vz) valid at its own local time tl[i]
(discs are advanced only when they take part in an event); cnt[i] counts changes of its
trajectory, so a scheduled pair event whose partner count moved on is stale (lazy
invalidation); side[i] (0 left / column, 1 right) and chan[i] (1 inside the slit
channel |x| < r) are kept as discrete flags, never re-derived from round-off positions.

Each disc keeps only its earliest physical event (pt, pk, pj; ec = the partner's count
then) and, combined with leaving its cell, its next event (et, ek, ej); a tournament
tree over the discs gives the global next event. On entering a cell a disc scans only
the three newly adjacent cells. Cells of width cw >= 2r and height ch >= 2r
bound the pair search to 3 x 3 cells; the top row is open upwards.

Geometry of the divider (two-compartment mode) as the region barred to disc CENTRES:
the rectangles |x| < r, z < h - S/2 and |x| < r, z > h + S/2. A centre meets their
vertical faces at x = +-r (bounce unless |z - h| < S/2, then it enters the channel) and,
inside the channel, their horizontal ends z = h -+ S/2 (the slit edges, a vz bounce).
So a centre crosses x = 0 exactly when |z - h| < S/2: the effusion opening is S itself.

Speed: the kernels allocate nothing, so they are compiled without numba's reference
counting (``_nrt=False``; otherwise every array handed to a helper costs atomic
incref/decref pairs, which made the loop ~1.7x slower) and the helpers are inlined.
The two decisions that are coin flips to the branch predictor, which side wins a match
in the event tree and whether a neighbour approaches, are taken without branching
(cmov / select); mispredicted, they cost more than the arithmetic they skipped.
"""

import math

import numpy as np
from numba import njit

from ._events import INF, fall_time, line_time, pair_time, rise_time
from ._layout import (C_CUT, C_ENTRY, C_GRAZE, C_STALE, C_TC, CH, CHECK, COLL_LOSS, CW,
                      DTS, DZP, E, EDGE_IMPULSE, EPS_FILL, EV_CELL, EV_CROSS, EV_DIVIDER,
                      EV_EDGE, EV_EXIT, EV_FLOOR, EV_PAIR, EV_WALL, FLOOR_ENERGY,
                      FLOOR_IMPULSE, G,
                      H, HALF_S, LAST_I, LAST_J, LAST_KIND, M, MAX_OVERLAP, MAX_SLIT_Z,
                      MODE, MODE_COLUMN, N_LEFT, NPROF, NX, NZ, PROF_SAMPLES, R, SAMPLE_K,
                      STATIC, T, T_OCC, TC, VB, VEL, VIOLATIONS, X0, XHI, XLO)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def advance(i, t, x, z, vx, vz, tl, g):
    """Move disc i along its parabola to time t (changes representation, not path)."""
    dt = t - tl[i]
    if dt != 0.0:
        x[i] += vx[i] * dt
        z[i] += (vz[i] - 0.5 * g * dt) * dt
        vz[i] -= g * dt
        tl[i] = t


@njit(cache=True, error_model="numpy", _nrt=False)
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def tree_update(tree, et, i, m):
    """Disc i has a new time et[i]: replay the matches on its path to the root, as
    tree_build would. The winner rides along in registers and is chosen without a
    branch: which side wins is a coin flip to the branch predictor, and a mispredicted
    branch on each of the log2(m) levels cost more than the rest of the update."""
    k = m + i
    wi = i
    wt = et[i]
    while k > 1:
        s = tree[k ^ 1]
        st = et[s]
        # the sibling wins if earlier, or on a tie when it is the left child
        take = (st < wt) | ((st == wt) & ((k & 1) == 1))
        wi = wi ^ ((wi ^ s) & -np.int64(take))
        wt = min(st, wt)
        k >>= 1
        tree[k] = wi


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def cell_insert(i, c, cell, head, nxt, prv):
    cell[i] = c
    prv[i] = -1
    nxt[i] = head[c]
    if head[c] >= 0:
        prv[head[c]] = i
    head[c] = i


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def cell_remove(i, cell, head, nxt, prv):
    c = cell[i]
    if prv[i] >= 0:
        nxt[prv[i]] = nxt[i]
    else:
        head[c] = nxt[i]
    if nxt[i] >= 0:
        prv[nxt[i]] = prv[i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def scan_pairs(i, t, jx0, jx1, jz0, jz1, x, z, vx, vz, tl, head, nxt, prm, iprm):
    """Earliest collision of disc i (at time t) with the discs of cells
    jx0 <= jx < jx1, jz0 <= jz < jz1 (clipped to the grid): (dt, partner)."""
    g = prm[G]
    nx = iprm[NX]
    sigma2 = 4.0 * prm[R] * prm[R]
    xi = x[i]
    zi = z[i]
    vxi = vx[i]
    vzi = vz[i]
    best = INF
    partner = -1
    for jz in range(max(jz0, 0), min(jz1, iprm[NZ])):
        for jx in range(max(jx0, 0), min(jx1, nx)):
            k = head[jz * nx + jx]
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


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def cell_exit(i, x, z, vx, vz, cell, prm, iprm):
    """Time until disc i leaves its cell, and the direction (0 -x, 1 +x, 2 -z, 3 +z)."""
    g = prm[G]
    nx = iprm[NX]
    ix = cell[i] % nx
    iz = cell[i] // nx
    cw = prm[CW]
    ch = prm[CH]
    best = INF
    d = -1
    if vx[i] > 0.0 and ix < nx - 1:
        best, d = line_time(prm[X0] + (ix + 1) * cw - x[i], vx[i]), 1
    elif vx[i] < 0.0 and ix > 0:
        best, d = line_time(x[i] - (prm[X0] + ix * cw), -vx[i]), 0
    if iz > 0:
        dt = fall_time(z[i] - iz * ch, vz[i], g)
        if dt < best:
            best, d = dt, 2
    if iz < iprm[NZ] - 1:  # the top row is open upwards
        dt = rise_time((iz + 1) * ch - z[i], vz[i], g)
        if dt < best:
            best, d = dt, 3
    return best, d


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _schedule(i, t, x, z, vx, vz, cell, prm, iprm, et, ek, ej, pt, pk, pj):
    """Next event of i: its earliest physical event (pt, pk, pj) or leaving its cell."""
    dt, d = cell_exit(i, x, z, vx, vz, cell, prm, iprm)
    if t + dt < pt[i]:
        et[i], ek[i], ej[i] = t + dt, EV_CELL, d
    else:
        et[i], ek[i], ej[i] = pt[i], pk[i], pj[i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def predict(i, t, x, z, vx, vz, tl, cnt, side, chan, cell, head, nxt, prm, iprm,
            et, ek, ej, ec, pt, pk, pj):
    """Earliest event of disc i (already advanced to t) against walls, slit, the discs
    of the 3 x 3 neighbouring cells, and its cell boundary."""
    r = prm[R]
    g = prm[G]
    xi = x[i]
    zi = z[i]
    vxi = vx[i]
    best = fall_time(zi - r, vz[i], g)  # the floor always comes
    kind = EV_FLOOR
    partner = -1
    if iprm[MODE] == MODE_COLUMN or side[i] == 1:
        if vxi > 0.0:
            dt = line_time(prm[XHI] - xi, vxi)
            if dt < best:
                best, kind, partner = dt, EV_WALL, 1
    if iprm[MODE] == MODE_COLUMN or side[i] == 0:
        if vxi < 0.0:
            dt = line_time(xi - prm[XLO], -vxi)
            if dt < best:
                best, kind, partner = dt, EV_WALL, 0
    if iprm[MODE] != MODE_COLUMN:
        toward = (side[i] == 1 and vxi < 0.0) or (side[i] == 0 and vxi > 0.0)
        away = (side[i] == 1 and vxi > 0.0) or (side[i] == 0 and vxi < 0.0)
        # signed distance from x = 0 towards the own side: round-off on the wrong
        # side of a line means "now"
        xs = xi if side[i] == 1 else -xi
        if chan[i] == 1:
            dt = fall_time(zi - (prm[H] - prm[HALF_S]), vz[i], g)
            if dt < best:
                best, kind, partner = dt, EV_EDGE, 0
            dt = rise_time(prm[H] + prm[HALF_S] - zi, vz[i], g)
            if dt < best:
                best, kind, partner = dt, EV_EDGE, 1
            if toward:
                dt = line_time(xs, abs(vxi))
                if dt < best:
                    best, kind, partner = dt, EV_CROSS, -1
            elif away:
                dt = line_time(r - xs, abs(vxi))
                if dt < best:
                    best, kind, partner = dt, EV_EXIT, -1
        elif toward:
            dt = line_time(xs - r, abs(vxi))
            if dt < best:
                best, kind, partner = dt, EV_DIVIDER, -1
    nx = iprm[NX]
    ix = cell[i] % nx
    iz = cell[i] // nx
    dt, k = scan_pairs(i, t, ix - 1, ix + 2, iz - 1, iz + 2, x, z, vx, vz, tl, head, nxt,
                       prm, iprm)
    if dt < best:
        best, kind, partner = dt, EV_PAIR, k
    pt[i], pk[i], pj[i] = t + best, kind, partner
    ec[i] = cnt[partner] if kind == EV_PAIR else 0
    _schedule(i, t, x, z, vx, vz, cell, prm, iprm, et, ek, ej, pt, pk, pj)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def predict_after_cell(i, t, d, x, z, vx, vz, tl, cnt, cell, head, nxt, prm, iprm,
                       et, ek, ej, ec, pt, pk, pj):
    """Disc i just entered a new cell moving in direction d: its earlier predictions
    still stand (any disc that changed course since has re-predicted against it), so
    only the strip of three cells that became adjacent needs scanning."""
    nx = iprm[NX]
    ix = cell[i] % nx
    iz = cell[i] // nx
    if d == 0:
        dt, k = scan_pairs(i, t, ix - 1, ix, iz - 1, iz + 2, x, z, vx, vz, tl, head, nxt,
                           prm, iprm)
    elif d == 1:
        dt, k = scan_pairs(i, t, ix + 1, ix + 2, iz - 1, iz + 2, x, z, vx, vz, tl, head,
                           nxt, prm, iprm)
    elif d == 2:
        dt, k = scan_pairs(i, t, ix - 1, ix + 2, iz - 1, iz, x, z, vx, vz, tl, head, nxt,
                           prm, iprm)
    else:
        dt, k = scan_pairs(i, t, ix - 1, ix + 2, iz + 1, iz + 2, x, z, vx, vz, tl, head,
                           nxt, prm, iprm)
    if t + dt < pt[i]:
        pt[i], pk[i], pj[i] = t + dt, EV_PAIR, k
        ec[i] = cnt[k]
    _schedule(i, t, x, z, vx, vz, cell, prm, iprm, et, ek, ej, pt, pk, pj)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def collide(i, j, t, x, z, vx, vz, lastc, prm, clock, counts):
    """Smooth inelastic hard-disc collision of i and j (both at time t). Elastic instead
    if either collided less than tc ago (TC model) or the normal speed is below
    v_elastic (cut-off): both guard against inelastic collapse."""
    dx = x[j] - x[i]
    dz = z[j] - z[i]
    inv = 1.0 / math.sqrt(dx * dx + dz * dz)
    nxx = dx * inv
    nzz = dz * inv
    vn = (vx[j] - vx[i]) * nxx + (vz[j] - vz[i]) * nzz
    if vn >= 0.0:  # round-off grazing contact: nothing to do
        counts[C_GRAZE] += 1
        return
    e = prm[E]
    if e < 1.0:
        if t - lastc[i] < prm[TC] or t - lastc[j] < prm[TC]:
            e = 1.0
            counts[C_TC] += 1
        elif -vn < prm[VEL]:
            e = 1.0
            counts[C_CUT] += 1
    p = 0.5 * (1.0 + e) * vn  # impulse on i along n (unit masses, reduced mass 1/2)
    vx[i] += p * nxx
    vz[i] += p * nzz
    vx[j] -= p * nxx
    vz[j] -= p * nzz
    clock[COLL_LOSS] += 0.25 * (1.0 - e * e) * vn * vn
    lastc[i] = t
    lastc[j] = t


@njit(cache=True, error_model="numpy", _nrt=False)
def sample(ts, x, z, vx, vz, tl, side, prm, iprm, ist, eps_t, eps_n, prof):
    """Record eps at ts and add a snapshot of every disc to the (side, z) histograms."""
    if iprm[MODE] != MODE_COLUMN:
        f = ist[EPS_FILL]
        eps_t[f] = ts
        eps_n[f] = ist[N_LEFT]
        ist[EPS_FILL] = f + 1
    nprof = iprm[NPROF]
    if nprof > 0:
        g = prm[G]
        dzp = prm[DZP]
        for k in range(x.shape[0]):
            dt = ts - tl[k]
            zk = z[k] + (vz[k] - 0.5 * g * dt) * dt
            b = int(zk / dzp)
            if b < nprof:
                vzk = vz[k] - g * dt
                s = side[k]
                prof[s, b, 0] += 1.0
                prof[s, b, 1] += vx[k] * vx[k]
                prof[s, b, 2] += vzk * vzk
        ist[PROF_SAMPLES] += 1


@njit(cache=True, error_model="numpy", _nrt=False)
def check_disc(i, t, x, z, vx, vz, tl, side, chan, cell, prm, iprm, clock, ist):
    """Test-mode invariant for disc i at time t: no overlap with any other disc (exact,
    against all of them), inside the walls, consistent side / channel / cell flags."""
    r = prm[R]
    g = prm[G]
    tol = 1e-9 * r
    xi, zi, _ = position(i, t, x, z, vx, vz, tl, g)
    bad = 0
    sigma2 = 4.0 * r * r
    for k in range(x.shape[0]):
        if k != i:
            xk, zk, _ = position(k, t, x, z, vx, vz, tl, g)
            d2 = (xk - xi) ** 2 + (zk - zi) ** 2
            if d2 < sigma2:
                ov = 2.0 * r - math.sqrt(d2)
                if ov > clock[MAX_OVERLAP]:
                    clock[MAX_OVERLAP] = ov
                if ov > tol:
                    bad += 1
    if zi < r - tol or xi < prm[XLO] - tol or xi > prm[XHI] + tol:
        bad += 1
    if iprm[MODE] != MODE_COLUMN:
        if side[i] == 1 and xi < -tol or side[i] == 0 and xi > tol:
            bad += 1
        if chan[i] == 1:
            if abs(xi) > r + tol or abs(zi - prm[H]) > prm[HALF_S] + tol:
                bad += 1
        elif abs(xi) < r - tol:
            bad += 1
    nx = iprm[NX]
    ix = cell[i] % nx
    iz = cell[i] // nx
    x0 = prm[X0] + ix * prm[CW]
    if xi < x0 - tol or xi > x0 + prm[CW] + tol or zi < iz * prm[CH] - tol:
        bad += 1
    if iz < iprm[NZ] - 1 and zi > (iz + 1) * prm[CH] + tol:
        bad += 1
    ist[VIOLATIONS] += bad


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def position(i, t, x, z, vx, vz, tl, g):
    dt = t - tl[i]
    return x[i] + vx[i] * dt, z[i] + (vz[i] - 0.5 * g * dt) * dt, vz[i] - g * dt


@njit(cache=True, error_model="numpy", _nrt=False)
def predict_all(t, x, z, vx, vz, tl, cnt, side, chan, cell, head, nxt, prm, iprm,
                et, ek, ej, ec, pt, pk, pj, tree):
    for i in range(x.shape[0]):
        advance(i, t, x, z, vx, vz, tl, prm[G])
    for i in range(x.shape[0]):
        predict(i, t, x, z, vx, vz, tl, cnt, side, chan, cell, head, nxt, prm, iprm,
                et, ek, ej, ec, pt, pk, pj)
    tree_build(tree, et)


@njit(cache=True, error_model="numpy", _nrt=False)
def run(x, z, vx, vz, tl, lastc, cnt, side, chan, cell, head, nxt, prv, et, ek, ej, ec,
        pt, pk, pj, tree, prm, iprm, clock, ist, counts, eps_t, eps_n, prof, occ_time, cross_out,
        t_end, pair_target, max_events, n_lo, n_hi):
    """Process events until time t_end, pair_target pair collisions in total,
    max_events events, or a slit crossing that leaves N_left <= n_lo or >= n_hi
    (0 = t_end reached, 1 = pair target, 2 = event budget, 3 = eps buffer full,
    4 = N_left bound). ``cross_out[d, n]`` counts crossings out of side d (0 left,
    1 right) while N_left = n; ``occ_time[n]`` is the time spent at N_left = n."""
    g = prm[G]
    r = prm[R]
    m = iprm[M]
    nx = iprm[NX]
    dts = prm[DTS]
    check = iprm[CHECK]
    n_ev = 0
    status = 0
    while True:
        i = tree[1]
        te = et[i]
        stop = te > t_end
        tcut = t_end if stop else te
        # samples due before this event (disc states are valid up to it)
        while dts > 0.0 and ist[SAMPLE_K] * dts <= tcut:
            if ist[EPS_FILL] >= eps_t.shape[0]:
                status = 3
                break
            sample(ist[SAMPLE_K] * dts, x, z, vx, vz, tl, side, prm, iprm, ist,
                   eps_t, eps_n, prof)
            ist[SAMPLE_K] += 1
        if status == 3:
            break
        if stop:
            clock[T] = t_end
            status = 0
            break
        clock[T] = te
        kind = ek[i]
        j = ej[i]
        ist[LAST_I] = i
        ist[LAST_J] = -1
        ist[LAST_KIND] = kind
        advance(i, te, x, z, vx, vz, tl, g)
        if kind == EV_PAIR:
            if cnt[j] != ec[i]:
                counts[C_STALE] += 1
                ist[LAST_KIND] = -1
            else:
                advance(j, te, x, z, vx, vz, tl, g)
                collide(i, j, te, x, z, vx, vz, lastc, prm, clock, counts)
                counts[EV_PAIR] += 1
                cnt[i] += 1
                cnt[j] += 1
                ist[LAST_J] = j
                predict(j, te, x, z, vx, vz, tl, cnt, side, chan, cell, head, nxt, prm,
                        iprm, et, ek, ej, ec, pt, pk, pj)
                tree_update(tree, et, j, m)
        elif kind == EV_FLOOR:
            z[i] = r
            vold = vz[i]
            vz[i] = -vold if iprm[STATIC] == 1 else 2.0 * prm[VB] - vold
            clock[FLOOR_IMPULSE] += vz[i] - vold
            clock[FLOOR_ENERGY] += 0.5 * (vz[i] * vz[i] - vold * vold)
            cnt[i] += 1
            counts[EV_FLOOR] += 1
        elif kind == EV_WALL:
            x[i] = prm[XHI] if j == 1 else prm[XLO]
            vx[i] = -vx[i]
            cnt[i] += 1
            counts[EV_WALL] += 1
        elif kind == EV_DIVIDER:
            x[i] = r if side[i] == 1 else -r
            if abs(z[i] - prm[H]) < prm[HALF_S]:
                chan[i] = 1  # through the slit mouth: path unchanged
                counts[C_ENTRY] += 1
            else:
                vx[i] = -vx[i]
                cnt[i] += 1
                counts[EV_DIVIDER] += 1
        elif kind == EV_EDGE:
            z[i] = prm[H] + prm[HALF_S] if j == 1 else prm[H] - prm[HALF_S]
            clock[EDGE_IMPULSE] -= 2.0 * vz[i]  # the slit edges carry a little weight
            vz[i] = -vz[i]
            cnt[i] += 1
            counts[EV_EDGE] += 1
        elif kind == EV_CROSS:
            x[i] = 0.0
            nl = ist[N_LEFT]
            occ_time[nl] += te - clock[T_OCC]
            clock[T_OCC] = te
            cross_out[side[i], nl] += 1
            if side[i] == 0:
                ist[N_LEFT] = nl - 1
                side[i] = 1
            else:
                ist[N_LEFT] = nl + 1
                side[i] = 0
            dzs = abs(z[i] - prm[H])
            if dzs > clock[MAX_SLIT_Z]:
                clock[MAX_SLIT_Z] = dzs
            counts[EV_CROSS] += 1
        elif kind == EV_EXIT:
            x[i] = r if side[i] == 1 else -r
            chan[i] = 0
            counts[EV_EXIT] += 1
        else:  # cell crossing: j is the direction 0 -x, 1 +x, 2 -z, 3 +z
            c = cell[i]
            cell_remove(i, cell, head, nxt, prv)
            if j == 0:
                c -= 1
            elif j == 1:
                c += 1
            elif j == 2:
                c -= nx
            else:
                c += nx
            cell_insert(i, c, cell, head, nxt, prv)
            counts[EV_CELL] += 1
        if kind == EV_CELL:
            predict_after_cell(i, te, j, x, z, vx, vz, tl, cnt, cell, head, nxt, prm, iprm,
                               et, ek, ej, ec, pt, pk, pj)
        else:
            predict(i, te, x, z, vx, vz, tl, cnt, side, chan, cell, head, nxt, prm, iprm,
                    et, ek, ej, ec, pt, pk, pj)
        tree_update(tree, et, i, m)
        if check > 0:
            if check == 1:
                check_disc(i, te, x, z, vx, vz, tl, side, chan, cell, prm, iprm, clock,
                           ist)
                if ist[LAST_J] >= 0:
                    check_disc(ist[LAST_J], te, x, z, vx, vz, tl, side, chan, cell, prm,
                               iprm, clock, ist)
            else:
                for k in range(x.shape[0]):
                    check_disc(k, te, x, z, vx, vz, tl, side, chan, cell, prm, iprm,
                               clock, ist)
        n_ev += 1
        if kind == EV_CROSS and (ist[N_LEFT] <= n_lo or ist[N_LEFT] >= n_hi):
            status = 4
            break
        if counts[EV_PAIR] >= pair_target:
            status = 1
            break
        if n_ev >= max_events:
            status = 2
            break
    nl = ist[N_LEFT]
    occ_time[nl] += clock[T] - clock[T_OCC]
    clock[T_OCC] = clock[T]
    return status
