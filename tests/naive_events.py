"""Brute-force next-event oracle for the particle engine: O(N^2), no cells, no queue.

Every candidate time is a root of a polynomial found with ``numpy.roots`` (not the
engine's closed forms), filtered by the geometric condition that makes it an event.
Kinds follow ``particles._layout``: 0 pair, 1 floor, 2 side wall, 3 divider face
(bounce or slit entry), 4 slit edge, 5 crossing of a divider's line, 6 leaving the slit
channel.

The box is described here from scratch: K compartments of width W side by side, the
column (K = 1) spanning 0 < x < W and K >= 2 compartments -K W/2 < x < K W/2; in a row
side walls close both ends, in a ring the box is periodic with period K W and a K-th
divider sits at its ends. Divider d joins compartments d and d + 1 (mod K) at the line
x = (d + 1 - K/2) W through a slit at height ``heights[d]``.
"""

import numpy as np

PAIR, FLOOR, WALL, DIVIDER, EDGE, CROSS, EXIT = range(7)


def _first_root(coeffs, ok):
    """Smallest real root t > 0 of the polynomial with ok(t) true, else inf."""
    c = np.trim_zeros(np.asarray(coeffs, float), "f")
    if c.size < 2:
        return np.inf
    best = np.inf
    for t in np.roots(c):
        if abs(t.imag) > 1e-9 * max(1.0, abs(t.real)):
            continue
        t = t.real
        if t > 0 and t < best and ok(t):
            best = t
    return best


def _line(m, K, W):
    """x of boundary line m (0..K) of the box."""
    return m * W if K == 1 else (m - K / 2) * W


def next_event(snap, r, g, heights, S, W, K, ring=False):
    """Earliest physical event of the snapshot (DataFrame x, z, vx, vz, side, chan at a
    common time) in a box of K compartments (1: the column): (dt, kind, {i, j})."""
    x, z, vx, vz = (snap[k].to_numpy() for k in ("x", "z", "vx", "vz"))
    side, chan = snap.side.to_numpy(), snap.chan.to_numpy()
    N = len(x)
    period = K * W
    found = []
    for i in range(N):
        k = side[i]
        # floor: z(t) = r on the way down
        found.append((_first_root([-g / 2, vz[i], z[i] - r], lambda t: vz[i] - g * t < 0),
                      FLOOR, {i}))
        lo, hi = _line(k, K, W), _line(k + 1, K, W)
        low_divider = (k - 1) % K if (ring or k > 0) else None
        high_divider = k if (ring or k < K - 1) else None
        if chan[i] == 0:
            if vx[i] > 0:
                found.append(((hi - r - x[i]) / vx[i],
                              WALL if high_divider is None else DIVIDER, {i}))
            elif vx[i] < 0:
                found.append(((lo + r - x[i]) / vx[i],
                              WALL if low_divider is None else DIVIDER, {i}))
        else:
            d = chan[i] - 1
            high = d == high_divider
            line, face = (hi, hi - r) if high else (lo, lo + r)
            for level in (heights[d] - S / 2, heights[d] + S / 2):
                found.append((_first_root([-g / 2, vz[i], z[i] - level], lambda t: True),
                              EDGE, {i}))
            if vx[i] != 0:
                if (vx[i] > 0) == high:  # towards the divider's line
                    found.append(((line - x[i]) / vx[i], CROSS, {i}))
                else:
                    found.append(((face - x[i]) / vx[i], EXIT, {i}))
        for j in range(i + 1, N):
            dx, dz = x[j] - x[i], z[j] - z[i]
            if ring:  # the nearest image through the seam
                dx -= period * np.round(dx / period)
            dvx, dvz = vx[j] - vx[i], vz[j] - vz[i]
            t = _first_root([dvx ** 2 + dvz ** 2, 2 * (dx * dvx + dz * dvz),
                             dx ** 2 + dz ** 2 - 4 * r * r],
                            lambda t: (dx + dvx * t) * dvx + (dz + dvz * t) * dvz < 0)
            found.append((t, PAIR, {i, j}))
    found = [f for f in found if f[0] > 0]
    return min(found, key=lambda f: f[0])
