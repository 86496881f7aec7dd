"""Allocation of the engine's arrays and the seeded initial state (plain numpy)."""

import numpy as np

from . import _layout as L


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


def allocate(N, n_left, prm, iprm, grid, rng, T0):
    """All arrays of a fresh simulation; ``grid = (x0, nx, cw, nz, ch)``."""
    r = prm[L.R]
    x0, nx, cw, nz, ch = grid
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
    ix = np.clip(((x - x0) / cw).astype(np.int64), 0, nx - 1)
    iz = np.clip((z / ch).astype(np.int64), 0, nz - 1)
    m = 1
    while m < N:
        m *= 2
    iprm[L.M] = m
    a = dict(
        x=x.astype(float), z=z.astype(float), vx=v[0].copy(), vz=v[1].copy(),
        tl=np.zeros(N), lastc=np.full(N, -np.inf), cnt=np.zeros(N, np.int64), side=side,
        chan=np.zeros(N, np.int64), cell=np.full(N, -1, np.int64),
        head=np.full(nx * nz, -1, np.int64), nxt=np.full(N, -1, np.int64),
        prv=np.full(N, -1, np.int64), et=np.full(m, np.inf), ek=np.zeros(N, np.int64),
        ej=np.zeros(N, np.int64), ec=np.zeros(N, np.int64), pt=np.zeros(N),
        pk=np.zeros(N, np.int64), pj=np.zeros(N, np.int64), tree=np.zeros(2 * m, np.int64),
        prm=prm, iprm=iprm, clock=np.zeros(L.N_CLOCK), ist=np.zeros(L.N_IST, np.int64),
        counts=np.zeros(L.N_COUNTS, np.int64),
        prof=np.zeros((2, int(iprm[L.NPROF]), 3)), occ_time=np.zeros(N + 1),
        cross_out=np.zeros((2, N + 1), np.int64),
    )
    c = iz * nx + ix
    for i in range(N):  # linked lists of the cells
        a["cell"][i] = c[i]
        a["nxt"][i] = a["head"][c[i]]
        if a["head"][c[i]] >= 0:
            a["prv"][a["head"][c[i]]] = i
        a["head"][c[i]] = i
    a["ist"][L.N_LEFT] = n_left
    return a


ARRAY_NAMES = ("x", "z", "vx", "vz", "tl", "lastc", "cnt", "side", "chan", "cell", "head",
               "nxt", "prv", "et", "ek", "ej", "ec", "pt", "pk", "pj", "tree", "prm", "iprm",
               "clock", "ist",
               "counts", "prof", "occ_time", "cross_out")
