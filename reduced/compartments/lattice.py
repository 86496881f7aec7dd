"""The hopping chain on the composition lattice: its sparse generator, its stationary law
when the product form fails, and exact mean first-passage times.

The states are the compositions (N_0, ..., N_{K-1}) of N into K parts, C(N+K-1, K-1) of
them (45451 for K = 3, N = 300). Each is ranked by the combinatorial number system: with
the bar positions ``b_i = N_0 + ... + N_{i-1} + i - 1`` (i = 1..K-1, "stars and bars"),
``rank = sum_i C(b_i, i)`` is a bijection onto 0..C(N+K-1, K-1) - 1, so a neighbour's
index is computed, not looked up. Across slit s joining a and b a disc hops a -> b at
the rate F_s(N_a) (or F_s(N_a, N_b) for a model with ``log_rate_pair``) and back.

Stationary law and first passages: by the subtraction-free elimination of Grassmann,
Taksar and Heyman (GTH; ``_gth.py``) on the generator stored as a band in rank order, so
every probability and every mean first-passage time keeps its relative accuracy however
metastable the chain (an LU solve of pi Q = 0 loses the far well once the spectral gap
is below ~1e-16 of the rates; the mean first-passage times of rare transitions likewise).
The rank order has a band of half-width ~C(N+K-2, K-2) (N + 1 for K = 3), so the cost
is ~sum over states of (its envelope)^2: ~N^4 / 4 = 2e9 for K = 3, N = 300 (about 1 s); K = 4 and 5 are for N of a few
tens. Both are checked up front.
"""

from dataclasses import dataclass, field
import time

import numpy as np
import scipy.sparse as sp
from scipy.special import comb, logsumexp

from reduced.core.system import count_at_least
from reduced.core.validation import check_memory, check_work, instance, integer, integer_array, real

from . import _gth
from ._convolve import compensated_cumsum
from .geometry import Compartments

__all__ = ["CompositionLattice", "generator", "as_generator", "lattice_log_pi", "LatticePassage", "mfpt",
           "cluster_passage"]


def _n_states(K, N):
    return int(comb(N + K - 1, K - 1, exact=True))


def _check_size(K, N, what="N and K"):
    S = _n_states(K, N)
    check_memory(8.0 * (3 * K + 20) * S, what, hint=f"the composition lattice of K = {K}, N = {N} has {S} states")
    return S


def _band(S, src, dst, val):
    """The rates as a band in rank order for ``_gth``: (band, w, lo, work)."""
    first = np.arange(S)
    np.minimum.at(first, np.maximum(src, dst), np.minimum(src, dst))
    lo = np.minimum.accumulate(first[::-1])[::-1].astype(np.int64)
    width = np.arange(S) - lo
    w = int(max(1, width.max()))
    check_memory(8.0 * S * (2 * w + 1), "N and K", hint=f"the generator's band is {S} x {2 * w + 1}")
    work = float(np.sum(width.astype(float) ** 2))
    check_work(work, "N and K", hint=f"the elimination of {S} states in a band of {2 * w + 1}")
    band = np.zeros((S, 2 * w + 1))
    np.add.at(band, (src, dst - src + w), val)
    return band, w, lo


@dataclass(frozen=True)
class CompositionLattice:
    """The compositions of N into K parts, indexed by their rank.

    Parameters
    ----------
    K : int
        >= 2.
    N : int
        >= 1.

    Attributes
    ----------
    size : int
        C(N+K-1, K-1).
    states : ndarray of int64, shape (size, K)
        ``states[i]`` is the composition of rank i (read-only).
    """

    K: int
    N: int
    size: int = field(init=False)
    states: np.ndarray = field(init=False, repr=False, compare=False)
    _binom: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        K = integer("K", self.K, lo=2)
        N = integer("N", self.N, lo=1)
        S = _check_size(K, N)
        set_ = object.__setattr__
        set_(self, "K", K)
        set_(self, "N", N)
        set_(self, "size", S)
        top = N + K
        binom = np.zeros((top, K), dtype=np.int64)
        for i in range(K):
            binom[:, i] = [comb(b, i, exact=True) for b in range(top)]
        set_(self, "_binom", binom)
        rows = _enumerate(K, N)
        states = np.empty_like(rows)
        states[self.index(rows)] = rows
        states.setflags(write=False)
        set_(self, "states", states)

    def index(self, counts):
        """Rank of one composition (shape (K,)) or of many (shape (m, K))."""
        c = np.asarray(counts, dtype=np.int64)
        bars = np.cumsum(c[..., :-1], axis=-1) + np.arange(self.K - 1)
        return self._binom[bars, np.arange(1, self.K)].sum(axis=-1)


def _enumerate(K, N):
    """All compositions of N into K parts (any order), vectorised."""
    rows = np.zeros((1, 0), dtype=np.int64)
    rem = np.array([N], dtype=np.int64)
    for _ in range(K - 1):
        cnt = rem + 1
        parent = np.repeat(np.arange(rem.size), cnt)
        value = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        rows = np.column_stack([rows[parent], value])
        rem = rem[parent] - value
    return np.column_stack([rows, rem])


def _transitions(comp, lat):
    """Every hop as (source rank, target rank, log rate)."""
    st = lat.states
    src, dst, lrate = [], [], []
    for s, (a, b) in enumerate(comp.slits):
        for k, j in ((a, b), (b, a)):
            sel = np.nonzero(st[:, k] > 0)[0]
            new = st[sel].copy()
            new[:, k] -= 1
            new[:, j] += 1
            pairs = np.stack([st[sel, k], st[sel, j]], axis=1)
            uniq, inv = np.unique(pairs, axis=0, return_inverse=True)
            lr = comp.log_rate_pairs(s, uniq[:, 0], uniq[:, 1])[inv.ravel()]
            src.append(sel)
            dst.append(lat.index(new))
            lrate.append(lr)
    return np.concatenate(src), np.concatenate(dst), np.concatenate(lrate)


def generator(compartments, lattice=None):
    """The generator Q of the chain on the composition lattice (scipy.sparse CSR):
    ``Q[a, b]`` is the rate of the hop a -> b, ``Q[a, a] = -sum_b Q[a, b]``.

    Parameters
    ----------
    compartments : Compartments
    lattice : CompositionLattice, optional
        Of the same K and N (made if not given).

    Returns
    -------
    Q : scipy.sparse.csr_matrix, shape (size, size)
    lattice : CompositionLattice
    """
    comp = instance("compartments", compartments, Compartments)
    lat = _lattice(comp, lattice)
    src, dst, lr = _transitions(comp, lat)
    return _assemble(lat.size, src, dst, np.exp(lr)), lat


def _lattice(comp, lattice):
    if lattice is None:
        return CompositionLattice(comp.K, comp.N)
    lat = instance("lattice", lattice, CompositionLattice)
    if (lat.K, lat.N) != (comp.K, comp.N):
        raise ValueError(f"lattice must have K = {comp.K}, N = {comp.N}, got K = {lat.K}, N = {lat.N}")
    return lat


def _assemble(S, src, dst, val):
    Q = sp.coo_matrix((val, (src, dst)), shape=(S, S)).tocsr()
    out = np.asarray(Q.sum(axis=1)).ravel()
    return (Q - sp.diags(out)).tocsr()


def lattice_log_pi(compartments, lattice=None):
    """``log pi`` over the lattice's compositions, with a diagnostic.

    Product case: the product form (``reduced.compartments.law``), evaluated at every
    composition. Generator case: the null vector of the generator by GTH elimination
    (module docstring).

    Returns
    -------
    log_pi : ndarray, shape (size,)
    lattice : CompositionLattice
    residual : float
        ``max_b |(pi Q)_b| / (pi_b |Q_bb|)``: the relative imbalance per state, computed
        in log space from the rates (0 in the product case, exact by construction).
    """
    comp = instance("compartments", compartments, Compartments)
    lat = _lattice(comp, lattice)
    if comp.case == "product":
        lF = comp.log_rates(0)
        lw = np.concatenate([[0.0], -compensated_cumsum(lF[1:])])
        lp = lw[lat.states].sum(axis=1)
        return lp - logsumexp(lp), lat, 0.0
    src, dst, lr = _transitions(comp, lat)
    band, w, lo = _band(lat.size, src, dst, np.exp(lr))
    piv = _gth.eliminate(band, w, lo, np.zeros(lat.size), np.zeros(lat.size))
    lp = _gth.stationary_log(band, w, lo, piv)
    if not np.all(np.isfinite(lp)):
        raise FloatingPointError("the stationary law on the lattice is not finite")
    lp = lp - logsumexp(lp)
    return lp, lat, _balance_residual(lat.size, src, dst, lr, lp)


def _balance_residual(S, src, dst, lr, lp):
    """max_b |inflow_b / outflow_b - 1| of pi, in log space (pi underflows in linear)."""
    lout = np.full(S, -np.inf)
    np.logaddexp.at(lout, src, lr)
    order = np.argsort(dst, kind="stable")
    keys, starts = np.unique(dst[order], return_index=True)
    lin = np.full(S, -np.inf)
    lin[keys] = np.logaddexp.reduceat((lp[src] + lr)[order], starts)
    return float(np.max(np.abs(np.expm1(lin - lp - lout))))


class _Forced(Compartments):
    """The same compartments, classified as the generator case."""

    def _classify(self):
        return "generator", np.ones(self.geometry.n_slits)


def as_generator(comp):
    """The same compartments, classified as the generator case."""
    return comp if comp.case == "generator" else _Forced(comp.geometry, comp.flux)


@dataclass(frozen=True)
class LatticePassage:
    """Exact mean first-passage times on the composition lattice (not to be confused with
    ``reduced.core.switching.FirstPassage``, an estimate from simulations).

    Attributes
    ----------
    mfpt : float
        Mean time from ``start`` to the first entry into the target set (the flux
        models' time units).
    times : ndarray, shape (size,)
        The mean first-passage time from every composition (0 on the target).
    start : ndarray of int, shape (K,)
    n_target : int
        Number of compositions in the target set.
    lattice : CompositionLattice
    residual : float
        ``max_a |(-Q_TT tau)_a - 1| / (rate out of a * tau_a)``: the backward equation's
        relative residual, recomputed from the rates.
    seconds : float
    """

    mfpt: float
    times: np.ndarray
    start: np.ndarray
    n_target: int
    lattice: object
    residual: float
    seconds: float


def _target_mask(lat, target):
    if callable(target):
        mask = np.asarray(target(lat.states))
        if mask.shape != (lat.size,) or mask.dtype != bool:
            raise ValueError(f"target must map the states (shape ({lat.size}, {lat.K})) to a boolean array of "
                             f"shape ({lat.size},)")
        return mask.copy()
    t = integer_array("target", target, lo=0)
    if t.ndim == 1:
        t = t[None, :]
    if t.ndim != 2 or t.shape[1] != lat.K or np.any(t.sum(axis=1) != lat.N):
        raise ValueError(f"target must be a composition or an array of compositions ({lat.K} counts summing to "
                         f"N = {lat.N}), or a function of the states")
    mask = np.zeros(lat.size, dtype=bool)
    mask[lat.index(t)] = True
    return mask


def mfpt(compartments, start, target, *, lattice=None):
    """Exact mean first-passage time from a composition to a set of compositions.

    Solves the backward equation ``sum_b Q_ab tau_b = -1`` for a outside the target,
    ``tau = 0`` on it, by GTH elimination (module docstring): every time keeps its
    relative accuracy however rare the passage, up to the double range (~1e308) and
    the cost of the band (K = 3 up to N ~ 300; K = 4, 5 for N of a few tens).

    Parameters
    ----------
    compartments : Compartments
    start : array of int, shape (K,)
        Counts summing to N.
    target : composition, array of compositions (m, K), or callable
        The target set; a callable maps ``lattice.states`` (shape (size, K)) to a
        boolean mask.
    lattice : CompositionLattice, optional

    Returns
    -------
    LatticePassage
    """
    t0 = time.perf_counter()
    comp = instance("compartments", compartments, Compartments)
    s = comp.geometry.counts(start, comp.N, name="start")
    lat = _lattice(comp, lattice)
    mask = _target_mask(lat, target)
    if not mask.any():
        raise ValueError("target must contain at least one composition")
    src, dst, lr = _transitions(comp, lat)
    rate = np.exp(lr)
    T = np.nonzero(~mask)[0]
    times = np.zeros(lat.size)
    residual = 0.0
    if T.size:
        tid = np.cumsum(~mask) - 1
        from_T = ~mask[src]
        inside = from_T & ~mask[dst]
        exits = np.bincount(tid[src[from_T & mask[dst]]], weights=rate[from_T & mask[dst]], minlength=T.size)
        a, b, q = tid[src[inside]], tid[dst[inside]], rate[inside]
        band, w, lo = _band(T.size, a, b, q)
        rhs = np.ones(T.size)
        piv = _gth.eliminate(band, w, lo, exits.copy(), rhs)
        if not np.all(piv > 0.0):
            raise ValueError("target must be reachable from every composition (the rates leave some without a way)")
        tau = _gth.passage_times(band, w, lo, piv, rhs)
        if not np.all(np.isfinite(tau)) or np.min(tau) <= 0.0:
            raise FloatingPointError("the mean first-passage times exceed double precision; use a smaller N")
        out = np.bincount(a, weights=q, minlength=T.size) + exits
        back = out * tau - np.bincount(a, weights=q * tau[b], minlength=T.size)
        residual = float(np.max(np.abs(back - 1.0) / (out * tau)))
        times[T] = tau
    return LatticePassage(float(times[lat.index(s)]), times, s, int(mask.sum()), lat, residual,
                        time.perf_counter() - t0)


def cluster_passage(compartments, *, source=0, destination=None, fraction=None, lattice=None):
    """Mean time for the cluster to move from compartment ``source`` to ``destination``
    (by default from one end of the row to the other).

    The start is the most probable composition, under the exact stationary law, among
    those whose largest compartment is ``source``; the target is every composition with
    at least ``ceil(fraction N)`` discs in ``destination``, ``fraction`` defaulting to the
    start's cluster fraction (the cluster has fully formed at the other end).

    Returns
    -------
    LatticePassage
    """
    comp = instance("compartments", compartments, Compartments)
    K, N = comp.K, comp.N
    source = integer("source", source, lo=0, hi=K - 1)
    destination = K - 1 if destination is None else integer("destination", destination, lo=0, hi=K - 1)
    if destination == source:
        raise ValueError(f"destination must differ from source = {source}")
    lp, lat, _ = lattice_log_pi(comp, lattice)
    st = lat.states
    own = st[:, source] == st.max(axis=1)
    start = st[np.nonzero(own)[0][np.argmax(lp[own])]]
    if fraction is None:
        need = int(start[source])
    else:
        # the smallest count with count / N >= fraction (on-grid tolerance of reduced.core.system)
        need = count_at_least(N, real("fraction", fraction, lo=0.0, hi=1.0, lo_open=True) - 0.5)
    return mfpt(comp, start, lambda states: states[:, destination] >= need, lattice=lat)


FirstPassage = LatticePassage  # its former name, which reduced.core.switching.FirstPassage also bore
