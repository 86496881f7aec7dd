"""Mean-field theory of K compartments: the flow, its Jacobian and the stationary states.

Without fluctuations the occupations obey (van der Meer, van der Weele and Lohse, PRE 63,
061304 (2001); for K = 2 the paper's eq. (dte) without noise)

    dN_k/dt = sum over the slits s of k of [F_s(N_j) - F_s(N_k)],

j the neighbour across s (``F_s(N_j, N_k) - F_s(N_k, N_j)`` for receiver-dependent
fluxes). Each slit carries a net current, so sum_k N_k = N is conserved and the flow
lives on the simplex. Linear stability is decided by the Jacobian's eigenvalues on the
subspace sum dN = 0 (the K-th eigenvalue, 0, belongs to the conserved total).

One shared flux F (every slit, up to constant factors c_s). At a stationary state the
current through every slit vanishes (L F(N) = 0 with L the slits' graph Laplacian, whose
null space is the constant vector), so every compartment has the same F(N_k), the
paper's eq. (stat) for each wall. A flux with one maximum (clustering: F falls once
n exceeds the peak) takes each value at most twice, so a stationary state has j
compartments at N_hi (above the peak) and K - j at N_lo (below it), with
``j N_hi + (K - j) N_lo = N`` and ``F(N_hi) = F(N_lo)``: j = 0 is the uniform state,
j = 1 the one-peaked (clustered) states, j >= 2 the multi-peaked ones, each in every
arrangement of its j high compartments along the row (or round the ring).

Stability of these states: the Jacobian is ``J = -L D`` with ``D = diag(F'(N_k))``. Its
eigenvalues on sum dN = 0 are minus those of the symmetric ``L^(1/2) D L^(1/2)``, so they
are real, and by Sylvester's law of inertia their signs are those of the quadratic form
of D on sum dN = 0, whatever the arrangement and whether row or ring: with d_hi =
F'(N_hi) < 0 < d_lo = F'(N_lo) there are ``j - 1 + [j/d_hi + (K-j)/d_lo > 0]`` unstable
directions. So only the uniform and the one-peaked states can be stable, and a one-peaked
state gains stability where ``1/d_hi + (K-1)/d_lo`` changes sign: at the saddle-node
(``reduced.compartments.branches``). The uniform state is stable while F'(N/K) > 0;
for the simplified flux in reduced units, F(n) = N^2 g(n/N) with g(x) = x^2 exp(-mu x^2)
(paper eqs. (const), (dte), (mu)), that is mu < K^2.
"""

from functools import lru_cache
from itertools import combinations
import math

import numpy as np

from reduced.core.validation import check_work, instance

from .geometry import Compartments, Geometry

__all__ = ["flow", "jacobian", "eigenvalues", "shared_eigenvalues", "arrangements", "state_rows", "state_columns",
           "STATE_COLUMNS"]


def _flux_pair(comp, s, n_from, n_to):
    return np.exp(comp.log_rate_pairs(s, np.atleast_1d(n_from), np.atleast_1d(n_to)))


def flow(compartments, n):
    """The mean-field flow ``dN_k/dt`` at occupations ``n``.

    Parameters
    ----------
    compartments : Compartments
    n : array, shape (K,)
        Real occupations >= 0 summing to N.

    Returns
    -------
    ndarray, shape (K,)
        ``dN_k/dt`` in discs per unit of the flux models' time; sums to 0.
    """
    comp = instance("compartments", compartments, Compartments)
    x = comp.geometry.occupations(n, comp.N)
    out = np.zeros(comp.K)
    for s, (a, b) in enumerate(comp.slits):
        current = float(_flux_pair(comp, s, x[a], x[b])[0] - _flux_pair(comp, s, x[b], x[a])[0])
        out[a] -= current
        out[b] += current
    return out


def _derivatives(comp, s, n_from, n_to):
    """(dF/dn_from, dF/dn_to) of slit s at one point: fourth-order central differences
    (one-sided second order at the ends 0 and N)."""
    N = comp.N
    out = []
    for arg in (0, 1):
        x0 = (n_from, n_to)[arg]
        h = 1e-3 * max(min(x0, N - x0), 1e-3 * N)

        def F(t):
            p = [n_from, n_to]
            p[arg] = t
            return float(_flux_pair(comp, s, p[0], p[1])[0])

        if x0 - 2 * h >= 0.0 and x0 + 2 * h <= N:
            d = (8.0 * (F(x0 + h) - F(x0 - h)) - (F(x0 + 2 * h) - F(x0 - 2 * h))) / (12.0 * h)
        elif x0 + 2 * h <= N:
            d = (-3.0 * F(x0) + 4.0 * F(x0 + h) - F(x0 + 2 * h)) / (2.0 * h)
        else:
            d = (3.0 * F(x0) - 4.0 * F(x0 - h) + F(x0 - 2 * h)) / (2.0 * h)
        out.append(d)
        if not comp.pair:
            out.append(0.0)
            break
    return out


def jacobian(compartments, n):
    """The Jacobian ``d(dN_k/dt)/dN_l`` (K x K) of the mean-field flow at ``n``, from
    numerical derivatives of the flux models (relative error ~1e-9). Its columns sum to
    zero (N is conserved)."""
    comp = instance("compartments", compartments, Compartments)
    x = comp.geometry.occupations(n, comp.N)
    J = np.zeros((comp.K, comp.K))
    for s, (a, b) in enumerate(comp.slits):
        # current a -> b: F(x_a, x_b) - F(x_b, x_a)
        fa, ta = _derivatives(comp, s, x[a], x[b])
        fb, tb = _derivatives(comp, s, x[b], x[a])
        dJ_da, dJ_db = fa - tb, ta - fb
        J[a, a] -= dJ_da
        J[a, b] -= dJ_db
        J[b, a] += dJ_da
        J[b, b] += dJ_db
    return J


def _sum_zero_basis(K):
    """Orthonormal basis (K x K-1) of the subspace sum dN = 0."""
    # e_k - 1/K (k < K - 1) lie in it and are independent
    return np.linalg.qr(np.eye(K)[:, :K - 1] - 1.0 / K)[0]


def _restricted_eigenvalues(J):
    """Eigenvalues of J on sum dN = 0, sorted by decreasing real part; real if J's
    imaginary parts vanish to 1e-12 of its scale."""
    K = J.shape[0]
    Q = _sum_zero_basis(K)
    ev = np.linalg.eigvals(Q.T @ J @ Q)
    ev = ev[np.argsort(-ev.real, kind="stable")]
    scale = max(1e-300, float(np.max(np.abs(ev)))) if ev.size else 1.0
    if np.all(np.abs(ev.imag) <= 1e-12 * scale):
        return ev.real.copy()
    return ev


def eigenvalues(compartments, n):
    """Eigenvalues of the Jacobian at ``n`` on the subspace sum dN = 0 (K - 1 of them),
    sorted by decreasing real part; the state is linearly stable if all are < 0.
    Real for one shared flux F (module docstring); complex ones can occur only for
    receiver-dependent fluxes."""
    return _restricted_eigenvalues(jacobian(compartments, n))


@lru_cache(maxsize=64)
def _root_laplacian(K, ring, weights):
    """``U_+ Lambda_+^(1/2)``: L^(1/2) on the range of the slits' Laplacian (K x K-1)."""
    lam, U = np.linalg.eigh(Geometry(K, ring).laplacian(np.array(weights)))
    keep = lam > 1e-12 * max(1.0, lam.max())
    R = U[:, keep] * np.sqrt(lam[keep])
    R.setflags(write=False)  # shared by the cache
    return R


def shared_eigenvalues(geometry, weights, d):
    """Eigenvalues of ``J = -L diag(d)`` on sum dN = 0 for the slits' Laplacian L (slit
    weights c_s), via the symmetric ``L^(1/2) diag(d) L^(1/2)`` (exactly real), sorted
    decreasing."""
    R = _root_laplacian(geometry.K, geometry.ring, tuple(float(c) for c in weights))
    ev = -np.linalg.eigvalsh(R.T @ (np.asarray(d, dtype=float)[:, None] * R))
    return np.sort(ev)[::-1]


def _symmetries(geom, weights):
    """The permutations of the compartments that map slits onto slits of equal weight."""
    ends = {frozenset(map(int, ab)): float(c) for ab, c in zip(geom.slits, weights)}
    good = []
    for p in geom.symmetries():
        if all(ends.get(frozenset((int(p[a]), int(p[b])))) == c for (a, b), c in zip(geom.slits, weights)):
            good.append(p)
    return good


def arrangements(geometry, j, weights=None):
    """The arrangements of j high compartments up to the geometry's symmetries (mirror
    for a row; rotations and mirrors for a ring; only those that keep slit weights).

    Returns
    -------
    list of (str, int)
        ``(pattern, multiplicity)``: pattern has "1" at the high compartments (the
        lexicographically largest of its orbit, so a cluster at the start of the row
        reads "100..."), multiplicity the size of its orbit.
    """
    K = geometry.K
    # every subset is visited in Python (~1e6 per second): count it as 100 steps each
    check_work(100.0 * math.comb(K, j) * 2 * K * K, "K", hint="the arrangements of the peaks are enumerated")
    w = np.ones(geometry.n_slits) if weights is None else weights
    perms = _symmetries(geometry, w)
    seen, out = set(), []
    for high in combinations(range(K), j):
        v = np.zeros(K, dtype=int)
        v[list(high)] = 1
        orbit = {"".join(map(str, v[p])) for p in perms}
        key = max(orbit)
        if key not in seen:
            seen.add(key)
            out.append((key, len(orbit)))
    return sorted(out, reverse=True)


def _type(j):
    return "uniform" if j == 0 else ("one-peaked" if j == 1 else "multi-peaked")


STATE_COLUMNS = ["peaks", "type", "arrangement", "multiplicity", "x_hi", "x_lo", "stable",
                 "unstable_directions", "max_eigenvalue", "eigenvalues"]


def state_rows(geom, weights, j, x_hi, x_lo, d_hi, d_lo, extra=None):
    """DataFrame rows for the j-peaked state (x_hi, x_lo) in each arrangement, with the
    eigenvalues of J = -L diag(d) (d = F' at the two levels, in the caller's units)."""
    K = geom.K
    rows = []
    pats = [("0" * K, 1)] if j == 0 else arrangements(geom, j, weights)
    for pat, mult in pats:
        high = np.array([c == "1" for c in pat])
        x = np.where(high, x_hi, x_lo)
        d = np.where(high, d_hi, d_lo)
        ev = shared_eigenvalues(geom, weights, d)
        row = dict(extra or {})
        row.update(peaks=j, type=_type(j), arrangement=pat, multiplicity=mult, x_hi=float(x_hi),
                   x_lo=float(x_lo), stable=bool(ev[0] < 0.0), unstable_directions=int(np.sum(ev > 0.0)),
                   max_eigenvalue=float(ev[0]), eigenvalues=tuple(float(e) for e in ev))
        for k in range(K):
            row[f"x{k}"] = float(x[k])
        rows.append(row)
    return rows


def state_columns(K, lead=()):
    return list(lead) + STATE_COLUMNS[:4] + [f"x{k}" for k in range(K)] + STATE_COLUMNS[4:]
