"""The collapse of a cluster past its saddle-node: the bottleneck law.

For K > 2 the one-peaked (clustered) state is born at a saddle-node, at mu_sn in the
simplified flux's reduced units (``saddle_node_mu``). Below mu_sn (stronger driving) the
cluster no longer has a stationary state, but the flow stays slow near the ghost of the
lost one: a cluster started in one compartment first relaxes onto the ghost, lingers
there, and then collapses abruptly into the uniform state (van der Meer, van der Weele,
Reimann and Lohse, PRL 88, 174302 (2002)).

Normal form. In reduced units (x_k = N_k/N, g(x) = x^2 exp(-mu x^2), time
tau = N F0 t) the flow is ``dx/dtau = -L g(x)`` with L the slits' Laplacian. At the fold
x* the Jacobian ``J = -L diag(g'(x*))`` has a zero mode on sum dx = 0: the right null
vector is ``v_k = 1/g'(x*_k)`` (it sums to zero exactly at the fold) and the left one
``w = L^+ v`` (``w^T J u = -v^T diag(g') u = -sum u = 0`` for every u on sum dx = 0).
Projecting x = x* + y v + ... onto w gives

    dy/dtau = a (mu - mu_sn) + b y^2,
    a = w . (-L dg/dmu) / (w . v),     dg/dmu = -x^4 exp(-mu x^2),
    b = (1/2) w . (-L g''(x*) v^2) / (w . v),

so the passage through the bottleneck takes ``pi / sqrt(a b (mu - mu_sn))`` (a b > 0
where the ghost exists, mu < mu_sn): the life time diverges like (mu_sn - mu)^(-1/2), with
this prefactor as the leading term; the time to reach the ghost from the start and to
leave it for the uniform state adds a finite amount.

``bottleneck(K)`` gives a, b and the prefactor; ``cluster_lifetime`` integrates the
mean-field flow of any :class:`Compartments` (any flux route, in its time units) from a
cluster in one compartment until that compartment holds a given fraction.
"""

from dataclasses import dataclass
import math

import numpy as np
from scipy.integrate import solve_ivp

from reduced.core.validation import flag, instance, integer, real

from .branches import levels, mu_folds, saddle_node_mu
from .geometry import Compartments, Geometry
from .meanfield import flow, jacobian

__all__ = ["Bottleneck", "bottleneck", "cluster_lifetime", "reduced_lifetime"]


@dataclass(frozen=True)
class Bottleneck:
    """Normal form of the one-peaked saddle-node of K compartments (reduced units).

    Attributes
    ----------
    K : int
    ring : bool
    mu_sn : float
        ``saddle_node_mu(K)``.
    x : ndarray, shape (K,)
        The state born there with the cluster in compartment 0 (an end of a row; in a
        ring every compartment is equivalent).
    a, b : float
        ``dy/dtau = a (mu - mu_sn) + b y^2`` along the zero mode (module docstring).
    prefactor : float
        ``pi / sqrt(a b)``: the life time is ``prefactor (mu_sn - mu)^(-1/2)`` to leading
        order, in units of tau = N F0 t.
    """

    K: int
    ring: bool
    mu_sn: float
    x: np.ndarray
    a: float
    b: float
    prefactor: float


def bottleneck(K, *, ring=False):
    """The saddle-node's normal form for the simplified flux in reduced units.

    Parameters
    ----------
    K : int
        Number of compartments, >= 3 (for K = 2 the one-peaked states are born at the
        pitchfork mu = 4, which has no bottleneck).
    ring : bool

    Returns
    -------
    Bottleneck
    """
    K = integer("K", K, lo=3, hi=10_000)
    geom = Geometry(K, flag("ring", ring))
    folds = mu_folds(K, 1)
    if len(folds) != 1:
        raise ValueError(f"K = {K}: expected one saddle-node of the one-peaked branch, found {len(folds)}")
    mu = saddle_node_mu(K)
    hi, lo = levels(K, 1, folds[0])
    x = np.full(K, lo)
    x[0] = hi
    L = geom.laplacian()
    e = np.exp(-mu * x * x)
    g1 = (2.0 * x - 2.0 * mu * x ** 3) * e
    g2 = (2.0 - 10.0 * mu * x * x + 4.0 * mu * mu * x ** 4) * e
    v = 1.0 / g1
    w = np.linalg.lstsq(L, v, rcond=None)[0]
    wv = float(w @ v)
    a = float(w @ (-L @ (-(x ** 4) * e))) / wv
    b = 0.5 * float(w @ (-L @ (g2 * v * v))) / wv
    if not a * b < 0.0 and not a * b > 0.0:
        raise FloatingPointError(f"K = {K}: degenerate normal form (a = {a}, b = {b})")
    # the ghost lies on the side mu < mu_sn, so a (mu - mu_sn) and b have the same sign there
    x.setflags(write=False)
    return Bottleneck(K, geom.ring, float(mu), x, a, b, math.pi / math.sqrt(abs(a * b)))


def cluster_lifetime(compartments, threshold, *, source=0, t_max=None, rtol=1e-10):
    """Mean-field life time of a cluster started with every disc in one compartment.

    Integrates ``dN/dt = flow(N)`` (``reduced.compartments.meanfield.flow``) from
    ``N_source = N`` until ``N_source / N`` falls to ``threshold``.

    Parameters
    ----------
    compartments : Compartments
    threshold : float
        Fraction in (0, 1) at which the cluster counts as collapsed; choose it between
        the ghost's cluster fraction and the uniform 1/K.
    source : int
        The compartment holding the cluster at t = 0.
    t_max : float, optional
        Give up after this time (the flux models' units); default ``1e6 N / F(N/K)``,
        a million relaxation times of the uniform state.
    rtol : float

    Returns
    -------
    float
        The life time in the flux models' time units; ``inf`` if the cluster outlives
        ``t_max`` (a stable cluster).
    """
    comp = instance("compartments", compartments, Compartments)
    thr = real("threshold", threshold, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    src = integer("source", source, lo=0, hi=comp.K - 1)
    N = comp.N
    n0 = np.zeros(comp.K)
    n0[src] = N
    rate = float(np.exp(comp.flux[0].log_rate(N / comp.K)))
    t_max = 1e6 * N / rate if t_max is None else real("t_max", t_max, lo=0.0, lo_open=True)

    def rhs(t, n):
        return flow(comp, np.clip(n, 0.0, N) * (N / max(np.clip(n, 0.0, N).sum(), 1e-300)))

    def crossed(t, n):
        return n[src] / N - thr
    crossed.terminal = True
    crossed.direction = -1

    # the start (every disc in one place) has F = 0 out of the empty ones: not stiff
    # there, but the approach to the ghost is; LSODA switches as needed
    sol = solve_ivp(rhs, (0.0, t_max), n0, method="LSODA", rtol=rtol, atol=1e-12 * N,
                    events=crossed, jac=lambda t, n: jacobian(comp, np.clip(n, 0.0, N)))
    if not sol.success:
        raise FloatingPointError(f"the mean-field flow failed: {sol.message}")
    hits = sol.t_events[0]
    return float(hits[0]) if hits.size else math.inf


def reduced_lifetime(K, mu, *, threshold=None, ring=False, N=10_000):
    """Mean-field life time, in units of tau = N F0 t, of a cluster started in
    compartment 0 for the simplified flux at ``mu`` (reduced units: independent of N up
    to the rounding of the flux model, so a large ``N`` is used).

    ``threshold`` defaults to the midpoint of the saddle-node's cluster fraction and 1/K.
    """
    from reduced.theory.models import SimplifiedFlux

    from .geometry import compartments

    K = integer("K", K, lo=3, hi=10_000)
    mu = real("mu", mu, lo=0.0, lo_open=True)
    if threshold is None:
        threshold = 0.5 * (bottleneck(K, ring=ring).x[0] + 1.0 / K)
    comp = compartments(K, SimplifiedFlux(N, mu), ring=ring)
    return N * cluster_lifetime(comp, threshold)
