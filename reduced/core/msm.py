"""Lag-time Markov models of integer trajectories (Markov state models, MSM).

The hopping chain assumes that n_left alone is Markov at every time scale; a disc that
has just crossed the slit and is likely to cross back says otherwise (docs/physics.md,
'The memory of slit passages'). A lag-time Markov model asks less: that n_left sampled
every ``lag`` samples (a lag time tau = lag dt) is Markov. Its transition matrix T(tau)
is estimated from the transitions ``x(t) -> x(t + tau)`` of trajectories sampled at a
fixed dt (every sample starts one: a sliding window), here by the reversible maximum
likelihood estimate, since the box's dynamics obey detailed balance in n_left at
stationarity. The implied timescales ``t_i = -tau / ln |lambda_i(T)|`` no longer depend
on tau once tau is longer than the memory; the Chapman-Kolmogorov test compares
``T(tau)^k`` with ``T(k tau)`` on sets of states; the mean first-passage time into a set
follows from a linear solve (J.-H. Prinz et al., J. Chem. Phys. 134, 174105 (2011)).

**Core sets (milestoning).** Where a trajectory recrosses the boundary between two
states many times within a short time, each recrossing is a transition of the lag-time
model but not of the slow process. Assigning every sample to the last *core* it visited
(disjoint intervals of states, e.g. n <= a and n >= b, or narrow cores around chosen
states; :func:`milestones`) removes that recrossing noise: a transition counts only once
the trajectory has reached the next core (C. Schuette et al., J. Chem. Phys. 134, 204105
(2011); Suarez et al., J. Chem. Theory Comput. 10, 2658 (2014)).

Everything here is statistics on integer trajectories: it knows nothing of discs or of
the chain, and works alike on both.
"""

from dataclasses import dataclass
import math
import warnings

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from .validation import array, integer, integer_array, real

MLE_TOL = 1e-12          # convergence of the stationary law in the reversible fixed point
MLE_MAX_ITERATIONS = 100_000
MAX_STATES = 4096        # a count matrix of at most 128 MiB


def _trajectories(trajectories, name="trajectories"):
    """A list of 1-D int64 arrays of states >= 0 (a 2-D array: one trajectory per row)."""
    if isinstance(trajectories, np.ndarray) and trajectories.ndim == 2:
        trajectories = list(trajectories)
    if (isinstance(trajectories, (str, bytes, np.ndarray)) or not hasattr(trajectories, "__len__")
            or len(trajectories) < 1):
        raise ValueError(f"{name} must be a non-empty sequence of 1-D arrays of states (integers >= 0), "
                         f"got {trajectories!r:.60}")
    out = []
    for i, x in enumerate(trajectories):
        a = integer_array(f"{name}[{i}]", x, lo=0)
        if a.ndim != 1:
            raise ValueError(f"{name}[{i}] must be a 1-D array of states, got shape {a.shape}")
        out.append(a)
    return out


def transition_counts(trajectories, lag, n_states=None):
    """Transitions ``x(t) -> x(t + lag)`` counted over every start t of every trajectory
    (a sliding window).

    Parameters
    ----------
    trajectories : sequence of 1-D arrays of int, or a 2-D array (one per row)
        States (integers >= 0), each trajectory sampled at one fixed interval.
        Trajectories shorter than ``lag + 1`` samples add nothing.
    lag : int
        The lag in samples (>= 1).
    n_states : int, optional
        Size of the count matrix (>= 1 and above every state; default the largest state
        + 1).

    Returns
    -------
    ndarray of int64, shape (n_states, n_states)
        ``C[i, j]``: transitions from i to j.

    Raises
    ------
    ValueError
        If no trajectory holds a pair of samples ``lag`` apart.
    """
    trajectories = _trajectories(trajectories)
    lag = integer("lag", lag, lo=1)
    top = max((int(x.max()) for x in trajectories if x.size), default=-1)
    if top >= MAX_STATES:
        raise ValueError(f"trajectories: states must lie below {MAX_STATES} (a count matrix of n^2 entries), got {top}")
    n = top + 1 if n_states is None else integer("n_states", n_states, lo=max(top + 1, 1), hi=MAX_STATES)
    if n < 1:
        raise ValueError("trajectories hold no sample")
    pairs = [x[:-lag] * n + x[lag:] for x in trajectories if x.size > lag]
    if not pairs:
        raise ValueError(f"trajectories: no trajectory holds a pair of samples lag = {lag} apart (each needs at least "
                         f"lag + 1 = {lag + 1} samples)")
    return np.bincount(np.concatenate(pairs), minlength=n * n).reshape(n, n).astype(np.int64)


def _counts(counts):
    c = array("counts", counts, lo=0.0, ndim=2)
    if c.shape[0] != c.shape[1] or c.shape[0] < 1:
        raise ValueError(f"counts must be a square matrix of transition counts, got shape {c.shape}")
    if not c.sum() > 0:
        raise ValueError("counts must hold at least one transition, got none")
    return c


def active_set(counts):
    """The states a Markov model can be estimated on: the largest strongly connected set
    of the transitions (each state reached from every other and back), where the
    reversible estimate is unique (Prinz et al. 2011, section IV.D). A state entered
    but never left, or left but never re-entered, falls out.

    Parameters
    ----------
    counts : array_like, shape (n, n)
        Transition counts (finite, >= 0, not all 0).

    Returns
    -------
    ndarray of int64
        The states, increasing; of several strongly connected sets the one that holds
        the most transitions.
    """
    c = _counts(counts)
    n_sets, label = connected_components(csr_matrix(c > 0), directed=True, connection="strong")
    weight = np.bincount(label, weights=c.sum(axis=1), minlength=n_sets)
    return np.nonzero(label == int(np.argmax(weight)))[0].astype(np.int64)


def reversible_transition_matrix(counts, tol=MLE_TOL, max_iterations=MLE_MAX_ITERATIONS):
    """Maximum-likelihood transition matrix under detailed balance.

    Maximises ``sum_ij C_ij log T_ij`` over the matrices T that are reversible with
    respect to some stationary law pi (``pi_i T_ij = pi_j T_ji``) by the fixed point
    ``x_ij <- (C_ij + C_ji) / (C_i / x_i + C_j / x_j)`` on the symmetric matrix
    ``x_ij = pi_i T_ij``, with ``C_i = sum_j C_ij`` and ``x_i = sum_j x_ij`` (G. R.
    Bowman et al., J. Chem. Phys. 131, 124101 (2009); Prinz et al. 2011, eq. 24). Where
    the counts are symmetric, ``T = C / C_i`` is reversible already and is the fixed
    point.

    Parameters
    ----------
    counts : array_like, shape (n, n)
        Transition counts on a connected set of states each left at least once
        (:func:`active_set`).
    tol : float
        Convergence: the largest change of pi in one iteration (> 0).
    max_iterations : int
        At most this many iterations (>= 1); a ``RuntimeWarning`` if they do not
        converge.

    Returns
    -------
    (ndarray, ndarray)
        T, shape (n, n), rows summing to 1, and its stationary law pi, shape (n,).
    """
    c = _counts(counts)
    tol = real("tol", tol, lo=0.0, lo_open=True)
    max_iterations = integer("max_iterations", max_iterations, lo=1)
    if active_set(c).size != c.shape[0]:
        raise ValueError("counts: every state must be reached from every other and back (strongly connected); "
                         "restrict the counts to their active_set")
    cs, ci = c + c.T, c.sum(axis=1)
    x = cs / cs.sum()
    xi = x.sum(axis=1)
    for _ in range(max_iterations):
        q = ci / xi
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(cs > 0, cs / (q[:, None] + q[None, :]), 0.0)
        x /= x.sum()
        xi_new = x.sum(axis=1)
        done = np.max(np.abs(xi_new - xi)) < tol
        xi = xi_new
        if done:
            break
    else:
        warnings.warn(f"reversible_transition_matrix: the fixed point did not converge to tol = {tol:g} in "
                      f"{max_iterations} iterations", RuntimeWarning, stacklevel=2)
    x = 0.5 * (x + x.T)  # symmetric to rounding, so detailed balance holds to rounding
    pi = x.sum(axis=1)
    return x / pi[:, None], pi / pi.sum()


@dataclass(frozen=True)
class MarkovModel:
    """A Markov model at one lag time, on the states of its active set.

    Attributes
    ----------
    states : ndarray of int64
        The states (of the trajectories) the model lives on, increasing.
    transition : ndarray, shape (n, n)
        T(tau) between them, rows summing to 1.
    stationary : ndarray, shape (n,)
        Its stationary law.
    counts : ndarray, shape (n, n)
        The transition counts it was estimated from.
    lag : int
        The lag in samples.
    dt : float
        The sampling interval; ``tau = lag * dt``.
    reversible : bool
        Whether T is the reversible estimate (else ``C_ij / C_i``).
    """

    states: np.ndarray
    transition: np.ndarray
    stationary: np.ndarray
    counts: np.ndarray
    lag: int
    dt: float
    reversible: bool

    @property
    def tau(self):
        """The lag time, ``lag * dt``."""
        return self.lag * self.dt

    def eigenvalues(self):
        """Eigenvalues of T, largest first (real for a reversible T: T is similar to the
        symmetric ``D^1/2 T D^-1/2``, D = diag(pi))."""
        if self.reversible:
            r = np.sqrt(self.stationary)
            lam = np.linalg.eigvalsh(0.5 * ((r[:, None] * self.transition / r[None, :])
                                            + (r[:, None] * self.transition / r[None, :]).T))
        else:
            lam = np.linalg.eigvals(self.transition).real
        return np.sort(lam)[::-1]

    def implied_timescales(self, k=None):
        """``t_i = -tau / ln |lambda_i|`` of the slowest ``k`` relaxations (i = 1..k;
        default all n - 1), in the units of dt; 0 where lambda_i = 0.

        Parameters
        ----------
        k : int, optional
            How many (1 <= k <= n - 1).

        Returns
        -------
        ndarray
        """
        n = self.states.size
        if n < 2:
            raise ValueError("the model has a single state: no relaxation, no implied timescale")
        k = n - 1 if k is None else integer("k", k, lo=1, hi=n - 1)
        lam = np.abs(self.eigenvalues()[1:k + 1])
        with np.errstate(divide="ignore"):
            return np.where(lam > 0, -self.tau / np.log(np.minimum(lam, 1.0 - 1e-16)), 0.0)

    def _indices(self, name, which):
        s = integer_array(name, which, lo=0)
        s = np.unique(np.atleast_1d(s))
        pos = np.searchsorted(self.states, s)
        if s.size < 1 or np.any(pos >= self.states.size) or np.any(self.states[np.minimum(pos, self.states.size - 1)]
                                                                    != s):
            raise ValueError(f"{name} must be a non-empty set of the model's states ({self.states.min()}.."
                             f"{self.states.max()}, {self.states.size} of them), got {np.atleast_1d(which)!r:.60}")
        return pos

    def mfpt(self, source, target):
        """Mean first-passage time from ``source`` into ``target``, in the units of dt.

        The expected number of lag steps m to reach the target solves
        ``(I - T_QQ) m_Q = 1`` on the states Q outside it (``m = 0`` inside); the source's
        states are weighted by the stationary law restricted to them (for a single state,
        its own MFPT), and steps are converted to time with tau. The passage is seen
        only at multiples of tau.

        Parameters
        ----------
        source, target : int or sequence of int
            Disjoint, non-empty sets of the model's states.

        Returns
        -------
        float
        """
        a, b = self._indices("source", source), self._indices("target", target)
        if np.intersect1d(a, b).size:
            raise ValueError("source and target must be disjoint sets of states")
        q = np.setdiff1d(np.arange(self.states.size), b)
        m = np.zeros(self.states.size)
        system = np.eye(q.size) - self.transition[np.ix_(q, q)]
        try:
            m[q] = np.linalg.solve(system, np.ones(q.size))
        except np.linalg.LinAlgError:
            raise ValueError("target: not reachable from every other state of the model (singular I - T)") from None
        if not np.all(np.isfinite(m)) or np.any(m[q] < 0.5):
            raise ValueError("target: not reachable from every other state of the model (ill-conditioned I - T)")
        w = self.stationary[a] / self.stationary[a].sum()
        return float(w @ m[a]) * self.tau


    def increment_ratio(self, nu, multiples):
        """The model's ``R(k tau) = Var[x(t + k tau) - x(t)] / (nu k tau)`` at stationarity,
        ``2 (Var x - Cov(x(0), x(k tau))) / (nu k tau)`` with the covariance from
        ``T^k``: the twin of ``reduced.core.estimators.increment_ratio`` for the model,
        with the states taken as the values of x (n_left).

        Parameters
        ----------
        nu : float
            The jumps per unit time that normalise R (> 0; the model has no jumps
            between its samples, so the measured passage rate).
        multiples : sequence of int
            k >= 1.

        Returns
        -------
        ndarray
            R at ``k tau`` for each k.
        """
        nu = real("nu", nu, lo=0.0, lo_open=True)
        ks = integer_array("multiples", multiples, lo=1, hi=10**6)
        if ks.ndim != 1 or ks.size < 1:
            raise ValueError(f"multiples must be a non-empty 1-D sequence of integers >= 1, got shape {ks.shape}")
        v = self.states - self.stationary @ self.states
        var = self.stationary @ (v * v)
        out, g, done = np.empty(ks.size), v.astype(float), 0
        for i in np.argsort(ks):
            for _ in range(int(ks[i]) - done):  # T^k v, one step at a time: k is small, T dense
                g = self.transition @ g
            done = int(ks[i])
            out[i] = 2.0 * (var - self.stationary @ (v * g)) / (nu * ks[i] * self.tau)
        return out


def markov_model(trajectories, lag, dt=1.0, *, reversible=True, n_states=None):
    """Estimate a Markov model at lag time ``lag * dt`` from trajectories.

    Parameters
    ----------
    trajectories : sequence of 1-D arrays of int, or a 2-D array (one per row)
        States (integers >= 0), sampled every ``dt`` (several replicas are pooled).
    lag : int
        Lag in samples (>= 1).
    dt : float
        Sampling interval (> 0).
    reversible : bool
        The reversible maximum-likelihood estimate
        (:func:`reversible_transition_matrix`), or the plain one ``C_ij / C_i``.
    n_states : int, optional
        As in :func:`transition_counts`.

    Returns
    -------
    MarkovModel
        On the :func:`active_set` of the counts.

    Examples
    --------
    A two-state chain that flips with probability 0.1 per step has the implied
    timescale -1 / ln(0.8) = 4.48 steps and the MFPT 10 steps:

    >>> import numpy as np
    >>> x = np.cumsum(np.random.default_rng(1).random(200_000) < 0.1) % 2
    >>> m = markov_model([x], lag=1)
    >>> round(float(m.implied_timescales()[0]), 1), round(m.mfpt(0, 1))
    (4.5, 10)
    """
    c = transition_counts(trajectories, lag, n_states)
    dt = real("dt", dt, lo=0.0, lo_open=True)
    if not isinstance(reversible, (bool, np.bool_)):
        raise ValueError(f"reversible must be True or False, got {reversible!r:.60}")
    states = active_set(c)
    sub = c[np.ix_(states, states)].astype(float)
    if reversible:
        T, pi = reversible_transition_matrix(sub)
    else:
        T = sub / sub.sum(axis=1, keepdims=True)
        lam, vec = np.linalg.eig(T.T)
        pi = np.abs(vec[:, int(np.argmax(lam.real))].real)
        pi /= pi.sum()
    return MarkovModel(states=states, transition=T, stationary=pi, counts=sub, lag=int(lag), dt=dt,
                       reversible=bool(reversible))


@dataclass(frozen=True)
class ChapmanKolmogorov:
    """The Chapman-Kolmogorov test of a Markov model at lag tau on sets of states.

    Attributes
    ----------
    multiples : ndarray of int
        k, the multiples of tau compared.
    predicted : ndarray, shape (n_sets, n_multiples)
        The probability to be in the set after k tau, starting in it with the stationary
        law restricted to it, by ``T(tau)^k``.
    estimated : ndarray, shape (n_sets, n_multiples)
        The same from the model estimated at lag k tau (one step).
    stderr : ndarray, shape (n_sets, n_multiples)
        The error of ``estimated``, ``sqrt(k (p - p^2) / n_A)`` with n_A the transitions
        at lag tau out of the set (Prinz et al. 2011, eq. 62).
    """

    multiples: np.ndarray
    predicted: np.ndarray
    estimated: np.ndarray
    stderr: np.ndarray


def _stay(model, states, steps):
    """Probability to be in ``states`` after ``steps`` steps of the model, starting there
    with its stationary law restricted to them; states outside the model are ignored."""
    idx = np.nonzero(np.isin(model.states, states))[0]
    if idx.size == 0:
        raise ValueError(f"sets: the set {states.tolist()!r:.60} holds no state of the model at lag {model.lag} "
                         f"(its active set: {model.states.tolist()!r:.60})")
    p = np.zeros(model.states.size)
    p[idx] = model.stationary[idx] / model.stationary[idx].sum()
    for _ in range(steps):
        p = p @ model.transition
    return float(p[idx].sum()), float(model.counts[idx].sum())


def chapman_kolmogorov(trajectories, lag, multiples, sets, dt=1.0, *, reversible=True):
    """Compare ``T(tau)^k`` with ``T(k tau)`` on sets of states, tau = ``lag * dt``.

    Parameters
    ----------
    trajectories : sequence of 1-D arrays of int, or a 2-D array
        As in :func:`markov_model`.
    lag : int
        The model's lag in samples (>= 1).
    multiples : sequence of int
        k >= 1, each with ``k * lag`` samples shorter than some trajectory.
    sets : sequence of sequences of int
        The sets of states compared (e.g. the two wells), each non-empty.
    dt : float
        Sampling interval (> 0).
    reversible : bool
        As in :func:`markov_model`.

    Returns
    -------
    ChapmanKolmogorov
        Agreement within ``stderr`` at every k says the model is Markov at tau on these
        sets.
    """
    ks = integer_array("multiples", multiples, lo=1)
    if ks.ndim != 1 or ks.size < 1:
        raise ValueError(f"multiples must be a non-empty 1-D sequence of integers >= 1, got shape {ks.shape}")
    if isinstance(sets, (str, bytes)) or not hasattr(sets, "__len__") or len(sets) < 1:
        raise ValueError(f"sets must be a non-empty sequence of sets of states, got {sets!r:.60}")
    sets = [np.atleast_1d(integer_array(f"sets[{i}]", s, lo=0)) for i, s in enumerate(sets)]
    if any(s.size < 1 for s in sets):
        raise ValueError("sets: every set must hold at least one state")
    longest = max(np.size(x) for x in _trajectories(trajectories))
    if int(ks.max()) * integer("lag", lag, lo=1) >= longest:
        raise ValueError(f"multiples: k lag must be shorter than the longest trajectory ({longest} samples), got k = "
                         f"{int(ks.max())} at lag = {lag}")
    base = markov_model(trajectories, lag, dt, reversible=reversible)
    pred, est, se = (np.full((len(sets), ks.size), math.nan) for _ in range(3))
    for j, k in enumerate(ks):
        long = markov_model(trajectories, int(k) * base.lag, dt, reversible=reversible)
        for i, s in enumerate(sets):
            pred[i, j], n_a = _stay(base, s, int(k))
            est[i, j], _ = _stay(long, s, 1)
            se[i, j] = math.sqrt(k * max(est[i, j] - est[i, j] ** 2, 0.0) / n_a) if n_a > 0 else math.nan
    return ChapmanKolmogorov(multiples=ks, predicted=pred, estimated=est, stderr=se)


def milestones(trajectories, cores):
    """Core-set (milestoning) trajectories: each sample assigned to the last core it
    visited.

    Parameters
    ----------
    trajectories : sequence of 1-D arrays of int, or a 2-D array
        States (integers >= 0).
    cores : sequence of (int, int)
        Disjoint intervals ``lo <= x <= hi`` of states, in increasing order; core i is
        state i of the result.

    Returns
    -------
    list of ndarray of int64
        Per trajectory, the index of the last core visited, from its first visit to a
        core on (the samples before it have no core and are dropped; a trajectory that
        visits none gives an empty array). Sampled at the trajectories' interval, for
        :func:`markov_model`.

    Examples
    --------
    >>> milestones([[5, 3, 2, 6, 9, 7, 5, 1]], [(0, 2), (8, 9)])
    [array([0, 0, 1, 1, 1, 0])]
    """
    trajectories = _trajectories(trajectories)
    c = integer_array("cores", cores)
    if c.ndim != 2 or c.shape[1] != 2 or c.shape[0] < 1:
        raise ValueError(f"cores must be a non-empty sequence of (lo, hi) intervals of states, got shape {c.shape}")
    if np.any(c[:, 0] > c[:, 1]) or np.any(c[1:, 0] <= c[:-1, 1]):
        raise ValueError(f"cores must be disjoint intervals lo <= hi in increasing order, got {c.tolist()!r:.80}")
    out = []
    for x in trajectories:
        k = np.searchsorted(c[:, 0], x, side="right") - 1  # the core whose lo is the last at or below x
        core = np.where((k >= 0) & (x <= c[np.maximum(k, 0), 1]), k, -1)
        hit = np.nonzero(core >= 0)[0]
        if hit.size == 0:
            out.append(np.zeros(0, dtype=np.int64))
            continue
        last = np.maximum.accumulate(np.where(core >= 0, np.arange(x.size), 0))
        out.append(core[last][hit[0]:].astype(np.int64))
    return out


def history_mfpt(trajectories, lag, source, target, dt=1.0):
    """MFPTs between two sets from a history-augmented Markov model: each sample labelled
    with the set it visited last, so that the model knows which way a passage is going.

    The augmented states are ``(x, h)`` with h = 0 after a visit to ``source`` and h = 1
    after one to ``target`` (:func:`milestones` of the two sets); the model at lag tau on
    them (not reversible: the label breaks detailed balance) gives the MFPT from the
    source into the target as the stationary weight of h = 0 over the flux from h = 0
    to h = 1 per unit time (Hill's relation; Suarez et al., J. Chem. Theory Comput. 10,
    2658 (2014)). Unlike the plain model's linear solve it does not assume that x is
    Markov at lag tau, and does not depend on tau for stationary data; it needs
    trajectories that go both ways.

    Parameters
    ----------
    trajectories : sequence of 1-D arrays of int, or a 2-D array
        States (integers >= 0), sampled every ``dt``.
    lag : int
        Lag in samples (>= 1).
    source, target : (int, int)
        The two sets, disjoint intervals ``lo <= x <= hi`` of states.
    dt : float
        Sampling interval (> 0).

    Returns
    -------
    (float, float)
        The MFPT from ``source`` into ``target`` and back, in the units of dt: for a
        residence from the entry into one set to the entry into the other, its mean.
    """
    trajectories = _trajectories(trajectories)
    cores = [tuple(integer_array(name, c, shape=(2,)).tolist()) for name, c in (("source", source),
                                                                                 ("target", target))]
    (a0, a1), (b0, b1) = cores
    if a0 > a1 or b0 > b1 or not (a1 < b0 or b1 < a0):
        raise ValueError(f"source and target must be disjoint intervals (lo, hi) with lo <= hi, got {cores[0]} and "
                         f"{cores[1]}")
    flip = a0 > b0
    label = milestones(trajectories, cores[::-1] if flip else cores)
    aug = [2 * x[x.size - h.size:] + (1 - h if flip else h) for x, h in zip(trajectories, label)]
    m = markov_model(aug, lag, dt, reversible=False)
    h = m.states % 2
    flow = m.stationary[:, None] * m.transition
    out = []
    for a in (0, 1):
        j = float(flow[np.ix_(h == a, h == 1 - a)].sum())
        if not j > 0:
            raise ValueError(f"trajectories: no passage from {'source' if a == 0 else 'target'} into "
                             f"{'target' if a == 0 else 'source'} at lag = {lag}")
        out.append(float(m.stationary[h == a].sum()) / j * m.tau)
    return out[0], out[1]


def _generator(rng):
    """A numpy Generator from None, a non-negative int, a SeedSequence or a Generator."""
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, (bool, np.bool_)) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise ValueError(f"rng must be None, a non-negative int, a SeedSequence or a Generator, got {rng!r:.60}")


def bootstrap(trajectories, statistic, n_resamples=100, *, rng=None):
    """Standard error of a statistic of trajectories by resampling them with replacement.

    Parameters
    ----------
    trajectories : sequence
        Independent pieces (replicas, or pieces of them much longer than the lag and the
        memory), passed on unchanged.
    statistic : callable
        ``statistic(list_of_trajectories) -> float``.
    n_resamples : int
        Resamples (>= 2).
    rng : None, int, numpy.random.SeedSequence or numpy.random.Generator
        Source of the resampling.

    Returns
    -------
    (float, float, ndarray)
        The statistic of all the trajectories, its bootstrap standard error (the
        resamples' standard deviation; resamples where it is not finite, or raises
        ValueError, are left out), and the resampled values.
    """
    if isinstance(trajectories, (str, bytes)) or not hasattr(trajectories, "__len__") or len(trajectories) < 2:
        raise ValueError(f"trajectories must be a sequence of at least 2 independent pieces, got {trajectories!r:.60}")
    if not callable(statistic):
        raise ValueError(f"statistic must be a callable of a list of trajectories, got {statistic!r:.60}")
    n_resamples = integer("n_resamples", n_resamples, lo=2, hi=10**5)
    gen = _generator(rng)
    pieces = list(trajectories)
    try:
        whole = float(statistic(pieces))
    except (TypeError, ValueError) as err:
        raise ValueError(f"statistic(trajectories) failed on all the trajectories: {err}") from None
    values = []
    for _ in range(n_resamples):
        pick = gen.integers(0, len(pieces), len(pieces))
        try:
            v = float(statistic([pieces[i] for i in pick]))
        except ValueError:
            v = math.nan
        values.append(v)
    values = np.array(values)
    ok = values[np.isfinite(values)]
    return whole, (float(ok.std(ddof=1)) if ok.size >= 2 else math.nan), values


__all__ = ["transition_counts", "active_set", "reversible_transition_matrix", "MarkovModel", "markov_model",
           "ChapmanKolmogorov", "chapman_kolmogorov", "milestones", "history_mfpt", "bootstrap"]
