"""Brute-force next-event oracle for the particle engine: O(N^2), no cells, no queue.

Every candidate time is a root of a polynomial found with ``numpy.roots`` (not the
engine's closed forms), filtered by the geometric condition that makes it an event.
Kinds follow ``particles._layout``: 0 pair, 1 floor, 2 side wall, 3 divider face
(bounce or slit entry), 4 slit edge, 5 crossing of x = 0, 6 leaving the slit channel.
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


def next_event(snap, r, g, h, S, W, two_compartments):
    """Earliest physical event of the snapshot (DataFrame x, z, vx, vz, side, chan at a
    common time): (dt, kind, {i, j})."""
    x, z, vx, vz = (snap[k].to_numpy() for k in ("x", "z", "vx", "vz"))
    side, chan = snap.side.to_numpy(), snap.chan.to_numpy()
    N = len(x)
    lo, hi = (-W + r, W - r) if two_compartments else (r, W - r)
    found = []
    for i in range(N):
        # floor: z(t) = r on the way down
        found.append((_first_root([-g / 2, vz[i], z[i] - r], lambda t: vz[i] - g * t < 0),
                      FLOOR, {i}))
        # side walls, only on the outer side of a compartment
        if not two_compartments or side[i] == 1:
            if vx[i] > 0:
                found.append(((hi - x[i]) / vx[i], WALL, {i}))
        if not two_compartments or side[i] == 0:
            if vx[i] < 0:
                found.append(((lo - x[i]) / vx[i], WALL, {i}))
        if two_compartments:
            s = 1.0 if side[i] == 1 else -1.0  # outward direction of this side
            inward = vx[i] * s < 0
            if chan[i]:
                for level in (h - S / 2, h + S / 2):
                    found.append((_first_root([-g / 2, vz[i], z[i] - level],
                                              lambda t: True), EDGE, {i}))
                target = 0.0 if inward else s * r
                if vx[i] != 0:
                    found.append(((target - x[i]) / vx[i], CROSS if inward else EXIT, {i}))
            elif inward:
                found.append(((s * r - x[i]) / vx[i], DIVIDER, {i}))
        for j in range(i + 1, N):
            dx, dz = x[j] - x[i], z[j] - z[i]
            dvx, dvz = vx[j] - vx[i], vz[j] - vz[i]
            t = _first_root([dvx ** 2 + dvz ** 2, 2 * (dx * dvx + dz * dvz),
                             dx ** 2 + dz ** 2 - 4 * r * r],
                            lambda t: (dx + dvx * t) * dvx + (dz + dvz * t) * dvz < 0)
            found.append((t, PAIR, {i, j}))
    found = [f for f in found if f[0] > 0]
    return min(found, key=lambda f: f[0])
