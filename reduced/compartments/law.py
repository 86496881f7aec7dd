"""The exact stationary law of the hopping chain on K compartments.

The chain: one disc crosses slit s from compartment k to its neighbour j at the rate
F_s(N_k) (paper eq. (stat) read as a rate; van der Meer, van der Weele and Lohse, PRE 63,
061304 (2001), for the flux model of K compartments). With F_s = c_s F for every slit
this is a zero-range process, and its stationary law has product form:

    pi(N_0, ..., N_{K-1}) = Z^-1 prod_k w(N_k),   w(n) = prod_{m=1}^{n} 1 / F(m),

on the compositions with N_0 + ... + N_{K-1} = N. Why: across every slit the chain is in
detailed balance with this pi, ``pi(n) c_s F(n_k) = pi(n - e_k + e_j) c_s F(n_j + 1)``,
because ``pi(n) / pi(n - e_k + e_j) = w(n_k) w(n_j) / (w(n_k - 1) w(n_j + 1)) =
F(n_j + 1) / F(n_k)``. Each jump is undone through the same slit with the same factor
c_s, so the argument holds slit by slit, for the row and the ring alike (for any graph
of slits); the one-disc walk is symmetric, its invariant measure uniform, so no
compartment gets a fugacity of its own. Consequences: the law is exchangeable (the same
for every arrangement, for row and ring; the geometry shapes only the dynamics, e.g. the
first-passage times of ``reduced.compartments.lattice``), and for K = 2 it is the
birth-death law ``pi(n) ~ w(n) w(N-n)`` of ``reduced.chain.exact``.

When the slits' F differ in shape (e.g. slits at different heights) detailed balance
fails: Kolmogorov's criterion on the square "a disc through slit a, another through slit
b, and back" holds only if F_a / F_b is constant. Rates that depend on the receiving
compartment too (``log_rate_pair``) break it in general. The law then comes from the
generator on the composition lattice (``Compartments.case == "generator"``).

Everything is in log space: w(n) spans thousands of orders of magnitude at N = 1e4.
The normalisation and the marginals are K-fold log-space convolutions (numba,
``_convolve.log_convolve``); the law of the largest occupation max_k N_k is, above N/2,
``K w(M) Z_{K-1}(N-M) / Z`` (one compartment can hold more than half), and below N/2 a
recursion over the truncation level (``_convolve.max_law_dp``).
"""

from dataclasses import dataclass
import math
import time

import numpy as np
from scipy.special import gammaln, logsumexp

from reduced.core.validation import check_memory, check_work, flag, flux_model, instance, integer, real

from . import _convolve
from .geometry import Compartments, compartments
from .lattice import as_generator, lattice_log_pi

__all__ = ["StationaryLaw", "stationary_law", "lattice_law", "ClusterLaw", "cluster_law", "cluster_fraction_distribution",
           "time_stationary_law", "law_work", "cluster_work", "EXACT_WORK"]


def _cut(N):
    """Drop terms below exp(-cut) of their sum: (N + 1) such terms add < 1e-17."""
    return 40.0 + math.log(N + 2.0)


@dataclass(frozen=True)
class StationaryLaw:
    """Exact stationary law of the chain on the compositions of N into K compartments.

    Attributes
    ----------
    K, N : int
    ring : bool
    case : {"product", "generator"}
        How it was computed: product form by convolution, or the null vector of the
        generator on the composition lattice (``reduced.compartments.lattice``).
    log_marginals : ndarray, shape (K, N+1)
        ``log P(N_k = n)`` for compartment k (rows are equal in the product case).
    log_weights : ndarray, shape (N+1,), or None
        Product case: ``log w(n) + tilt n`` with ``w(n) = prod_{m<=n} 1/F(m)`` in the flux
        model's rate units (F of slit 0). The tilt multiplies every composition's weight
        by ``exp(tilt N)``, which leaves the law unchanged and keeps the logs small (at
        N = 1e4, log w itself reaches 1e5, whose rounding error is 1e-11).
    log_Z : float or None
        Product case: ``log sum over compositions of prod_k w(N_k) exp(tilt N_k)``; the
        untilted normalisation is ``log_Z - tilt N``.
    tilt : float
        Product case: the tilt (0 otherwise).
    lattice : CompositionLattice or None
        Generator case: the compositions, in the order of ``log_pi``.
    log_pi : ndarray, shape (n_states,), or None
        Generator case: ``log pi`` of every composition.
    residual : float
        Generator case: ``max_b |(pi Q)_b| / max_b (pi_b |Q_bb|)``, the relative
        imbalance of the returned law; 0 in the product case.
    seconds : float
        Wall time of the computation.
    """

    K: int
    N: int
    ring: bool
    case: str
    log_marginals: np.ndarray
    log_weights: np.ndarray = None
    log_Z: float = None
    tilt: float = 0.0
    lattice: object = None
    log_pi: np.ndarray = None
    residual: float = 0.0
    seconds: float = 0.0

    @property
    def marginals(self):
        """``P(N_k = n)``, shape (K, N+1)."""
        return np.exp(self.log_marginals)

    @property
    def mean(self):
        """Mean occupations ``<N_k>``, shape (K,)."""
        return self.marginals @ np.arange(self.N + 1.0)

    def log_probability(self, counts):
        """``log pi`` of one composition (K counts summing to N)."""
        c = np.asarray(counts)
        if c.shape != (self.K,) or not np.issubdtype(c.dtype, np.integer) or c.min() < 0 or int(c.sum()) != self.N:
            raise ValueError(f"counts must be {self.K} non-negative integers summing to N = {self.N}, got {counts!r}")
        if self.case == "product":
            return float(self.log_weights[c].sum() - self.log_Z)
        return float(self.log_pi[self.lattice.index(c)])


_INSTEAD = ("for large N sample the compositions instead (reduced.compartments.gillespie.simulate, or the "
            "Langevin equation of reduced.compartments.langevin), or take the stable states of the mean field "
            "(reduced.compartments.branches.stationary_states)")


# Steps an exact law may take by default: ~5 min at the ~3e9 steps/s of the cluster
# recursion (N = 1e5, K = 3 took 4.2 s); beyond it sampling is the faster route
EXACT_WORK = 1e12


def law_work(K, N):
    """Steps of the product-form normalisation at worst: K - 1 log-space convolutions
    of N + 1 terms, (N + 1)^2 / 2 pairs each."""
    return 0.5 * (K - 1) * (N + 1.0) ** 2


def cluster_work(K, N):
    """Steps of :func:`cluster_law` in the product case: the law (:func:`law_work`), the
    powers of the truncated weights (at worst) and, exactly, the inner steps of the
    recursion over the truncation level (``_convolve.max_law_dp``: at level M, for
    p = 2..K-1, n = M..N - (K-p)(M+1) with p terms each), summed in closed form."""
    K, N = float(K), float(N)
    m0 = math.ceil(N / K) - 1.0
    work = law_work(K, N) + sum((p * m0 + 1.0) * (m0 + 1.0) for p in range(2, int(K)))  # g * trunc, p = 2..K-1
    top = math.floor(N / 2) - 1.0  # the last level that raises the truncation
    for p in range(2, int(K)):
        c, d = N + 1.0 - (K - p), K - p + 1.0  # n counts c - d M at level M, while positive
        hi = min(top, math.floor((c - 1.0) / d))
        if hi >= m0 + 1.0:
            L = hi - m0
            work += p * (L * c - d * (m0 + 1.0 + hi) * L / 2.0)
    return work + K * max(N / 2 - m0, 0.0)


_LOG_P_ERROR = 1e-3  # largest rounding of log P (relative error of P) a law may carry


def _check_resolution(lw, K):
    """Refuse log weights whose size leaves their differences unresolved: a composition's
    log weight sums K of them, each rounded to ~1 ulp, and the law compares sums formed
    along different routes, so log P carries ~K ulp of the largest. Beyond _LOG_P_ERROR
    (|log w| > 1.5e12 for K = 3) mathematically equal weights come out different and
    the normalisation is wrong by factors up to K (at mu = 1e300 the convolutions lost
    every term and raised FloatingPointError)."""
    scale = float(np.max(np.abs(lw)))
    err = K * scale * np.finfo(float).eps
    if not err <= _LOG_P_ERROR:
        raise ValueError(f"compartments: the flux model's log weights log w(n) = -sum_(m<=n) log F(m) reach "
                         f"{scale:.3g}, so log P would be rounded by ~{err:.3g}, more than the {_LOG_P_ERROR:g} "
                         f"allowed (|log w| <= {_LOG_P_ERROR / (K * np.finfo(float).eps):.3g} for K = {K}): a flux "
                         "this steep (e.g. SimplifiedFlux with a huge mu) holds every disc in one compartment, "
                         "P(max_k N_k = N) -> 1; lower mu or N for the exact law")


def _product_parts(comp):
    """log w (tilted), log Z_{K-1}(n) over n = 0..N, log Z_K(N), the tilt theta."""
    K, N = comp.K, comp.N
    check_memory(8.0 * (K + 2) * (N + 1), "N and K")
    check_work(law_work(K, N), f"the exact law of N = {N} discs in K = {K} compartments", _INSTEAD,
               default=EXACT_WORK)
    lF = comp.log_rates(0)
    lw = np.concatenate([[0.0], -_convolve.compensated_cumsum(lF[1:])])
    _check_resolution(lw, K)
    # an exponential tilt w(n) -> w(n) exp(theta n) changes every composition's weight by
    # exp(theta N): the law not at all. This one gives the heavier of the uniform and the
    # all-in-one compositions weight ~1, so the logs that matter stay small (absolute
    # rounding error ~1e-16 of their size)
    base, extra = divmod(N, K)
    uniform = (K - extra) * lw[base] + extra * lw[min(base + 1, N)]
    theta = -max(uniform, lw[N]) / N
    lw = lw + theta * np.arange(N + 1)
    cut = _cut(N)
    lZ = {1: lw}

    def power(q):  # log Z_q over 0..N, by squaring: Z_4 = Z_2 * Z_2 (Z_3 is never needed)
        if q not in lZ:
            if q % 2 == 0:
                h = power(q // 2)
                lZ[q] = _convolve.log_convolve(h, h, N + 1, cut, True)
            else:
                lZ[q] = _convolve.log_convolve(power(q - 1), lw, N + 1, cut, False)
        return lZ[q]

    lZm = power(K - 1)
    lZK = float(logsumexp(lw + lZm[::-1]))
    if not np.all(np.isfinite(lZm)) or not math.isfinite(lZK):
        raise FloatingPointError("the product-form normalisation is not finite")
    return lw, lZm, lZK, theta


def lattice_law(compartments, lattice=None):
    """The exact stationary law from the generator on the composition lattice, as a
    :class:`StationaryLaw` with ``case="generator"``
    (whatever the compartments' case: this is the route for rates that break the
    product form, and a check of it where they do not)."""
    t0 = time.perf_counter()
    comp = instance("compartments", compartments, Compartments)
    lp, lat, residual = lattice_log_pi(as_generator(comp), lattice)
    K, N = comp.K, comp.N
    log_marg = np.empty((K, N + 1))
    for k in range(K):
        order = np.argsort(lat.states[:, k], kind="stable")
        _, starts = np.unique(lat.states[order, k], return_index=True)
        log_marg[k] = np.logaddexp.reduceat(lp[order], starts)
    return StationaryLaw(K, N, comp.ring, "generator", log_marg, lattice=lat, log_pi=lp, residual=residual,
                         seconds=time.perf_counter() - t0)


def stationary_law(compartments):
    """The exact stationary law of the chain on the compositions (N_0, ..., N_{K-1}).

    Product case (``compartments.case == "product"``): the zero-range product form
    (module docstring), normalised by log-space convolution in O(K N^2) at worst and far
    less in practice (K = 5, N = 1e4 takes ~0.1 s; see :func:`time_stationary_law`).
    Generator case: the null vector of the generator on the composition lattice
    (:func:`reduced.compartments.lattice.lattice_law`; K = 3 up to N ~ 300).

    Parameters
    ----------
    compartments : Compartments

    Returns
    -------
    StationaryLaw

    Raises
    ------
    ValueError
        Product case: a call whose work (:func:`law_work`) exceeds
        ``reduced.core.validation.check_work`` (the message says what to use instead),
        or a flux so steep that the log weights lose their differences to rounding.
    """
    comp = instance("compartments", compartments, Compartments)
    if comp.case != "product":
        return lattice_law(comp)
    t0 = time.perf_counter()
    K, N = comp.K, comp.N
    lw, lZm, lZK, theta = _product_parts(comp)
    lm = lw + lZm[::-1] - lZK
    log_marg = np.broadcast_to(lm, (K, N + 1)).copy()
    return StationaryLaw(K, N, comp.ring, "product", log_marg, lw, lZK, theta, None, None, 0.0,
                         time.perf_counter() - t0)


@dataclass(frozen=True)
class ClusterLaw:
    """Exact stationary law of the largest occupation, ``max_k N_k``.

    Attributes
    ----------
    M : ndarray of int, shape (m,)
        The possible values ceil(N/K) .. N.
    log_p : ndarray, shape (m,)
        ``log P(max_k N_k = M)`` (-inf only where the probability is exactly 0).
    K, N : int
    case : {"product", "generator"}
    seconds : float
    """

    M: np.ndarray
    log_p: np.ndarray
    K: int
    N: int
    case: str
    seconds: float

    @property
    def fractions(self):
        """``M / N``, the cluster fraction."""
        return self.M / self.N

    @property
    def p(self):
        """``P(max_k N_k = M)`` (values below ~1e-308 underflow to 0)."""
        return np.exp(self.log_p)


def _product_max_law(comp, law):
    K, N = comp.K, comp.N
    lw, lZK = law.log_weights, law.log_Z
    M_lo = -(-N // K)
    out = np.full(N + 1, -np.inf)
    half = N // 2
    if half >= M_lo:
        check_memory(8.0 * (K * (N + 1) * 2 + (K + 1) ** 2), "N and K")
        m0 = M_lo - 1
        trunc = lw[:m0 + 1]
        cut = _cut(N)
        f = np.full((K, N + 1), -np.inf)
        f[0, 0] = 0.0
        f[1, :m0 + 1] = trunc
        g = trunc
        for p in range(2, K):
            g = _convolve.log_convolve(g, trunc, min(N, p * m0) + 1, cut, p == 2)
            n_hi = N - (K - p) * (m0 + 1)
            if n_hi >= 0:
                f[p, :n_hi + 1] = g[:n_hi + 1] if g.size > n_hi else np.concatenate(
                    [g, np.full(n_hi + 1 - g.size, -np.inf)])
        lbinom = np.full((K + 1, K + 1), -np.inf)
        for p in range(K + 1):
            for r in range(p + 1):
                lbinom[p, r] = gammaln(p + 1) - gammaln(r + 1) - gammaln(p - r + 1)
        _convolve.max_law_dp(f, lw, lbinom, N, K, m0, cut, out)
    out = out - lZK
    # above N/2 one compartment at most holds M: P(max = M) = K P(N_0 = M)
    M_hi = np.arange(max(half + 1, M_lo), N + 1)
    out[M_hi] = math.log(K) + law.log_marginals[0, M_hi]
    Ms = np.arange(M_lo, N + 1)
    return Ms, out[M_lo:]


def cluster_law(compartments):
    """The exact stationary law of the largest occupation ``max_k N_k`` (the cluster).

    Product case: exact in log space; in the product form the law is exchangeable, so
    it is the same for the row and the ring. Generator case: summed over the lattice law.

    Parameters
    ----------
    compartments : Compartments

    Returns
    -------
    ClusterLaw

    Raises
    ------
    ValueError
        Product case: a call whose work (:func:`cluster_work`, O(K^2 N^2)) exceeds
        ``$SANDDEMON_MAX_WORK`` or, when that is unset, :data:`EXACT_WORK` (a few
        minutes; N = 1e7 in K = 3 would take ~12 h): the message says what to use instead;
        or a flux so steep that the log weights lose their differences to rounding.
    """
    comp = instance("compartments", compartments, Compartments)
    t0 = time.perf_counter()
    if comp.case == "product":
        check_work(cluster_work(comp.K, comp.N), f"the exact law of the cluster of N = {comp.N} discs in "
                   f"K = {comp.K} compartments (O(K^2 N^2))", _INSTEAD, default=EXACT_WORK)
        Ms, lp = _product_max_law(comp, stationary_law(comp))
    else:
        law = lattice_law(comp)
        mx = law.lattice.states.max(axis=1)
        Ms = np.arange(-(-comp.N // comp.K), comp.N + 1)
        order = np.argsort(mx, kind="stable")
        keys, starts = np.unique(mx[order], return_index=True)
        sums = np.logaddexp.reduceat(law.log_pi[order], starts)
        lp = np.full(Ms.size, -np.inf)
        lp[keys - Ms[0]] = sums
    if np.any(np.isnan(lp)):
        raise FloatingPointError("the law of the cluster produced NaN")
    return ClusterLaw(Ms, lp, comp.K, comp.N, comp.case, time.perf_counter() - t0)


def cluster_fraction_distribution(model, K=None, *, ring=False):
    """The exact stationary law of the cluster fraction ``max_k N_k / N``.

    Parameters
    ----------
    model : FluxModel or Compartments
        One flux model for every slit of K compartments (a row unless ``ring``), or a
        ready :class:`Compartments` (then K is taken from it).
    K : int
        Number of compartments (>= 2); required with a flux model.
    ring : bool

    Returns
    -------
    fractions : ndarray, shape (m,)
        ``M / N`` for M = ceil(N/K) .. N.
    probabilities : ndarray, shape (m,)
        ``P(max_k N_k = M)``; they sum to 1 (entries below ~1e-308 underflow to 0; see
        :func:`cluster_law` for the logarithms).
    """
    if isinstance(model, Compartments):
        comp = model
        if K is not None and integer("K", K, lo=2) != comp.K:
            raise ValueError(f"K must be None or {comp.K} (the compartments' K), got {K!r}")
    else:
        flux_model("model", model)
        if K is None:
            raise ValueError("K must be given (an integer >= 2) with a flux model")
        comp = compartments(integer("K", K, lo=2), model, ring=flag("ring", ring))
    cl = cluster_law(comp)
    return cl.fractions, cl.p


def time_stationary_law(K=5, N=10_000, mu=None, *, repeat=5):
    """Time the product-form law for the simplified flux in reduced units (a benchmark:
    prints nothing, returns a dict).

    Reports the median and the fastest of ``repeat`` runs of :func:`stationary_law` and
    of :func:`cluster_law` (which includes the law), in wall seconds and in CPU seconds
    of this process (on a shared machine the CPU time is the steadier number).

    Parameters
    ----------
    K, N : int
    mu : float, optional
        Default: half way between the one-peaked saddle-node and K^2, where clustered
        and uniform states coexist.
    repeat : int
    """
    from reduced.theory.models import SimplifiedFlux

    from .branches import saddle_node_mu
    K = integer("K", K, lo=2)
    N = integer("N", N, lo=1)
    repeat = integer("repeat", repeat, lo=1, hi=1000)
    mu = 0.5 * (saddle_node_mu(K) + K * K) if mu is None else real("mu", mu, lo=0.0)
    comp = compartments(K, SimplifiedFlux(N, mu))
    cluster_law(compartments(3, SimplifiedFlux(8, 5.0)))  # compile outside the timing
    out = {"K": K, "N": N, "mu": float(mu), "repeat": repeat}
    for name, f in (("law", stationary_law), ("cluster", cluster_law)):
        wall, cpu = [], []
        for _ in range(repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            f(comp)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        out.update({f"{name}_seconds": float(np.median(wall)), f"{name}_min": float(np.min(wall)),
                    f"{name}_cpu_seconds": float(np.median(cpu))})
    return out
