"""Gillespie simulation of the two-compartment hopping model.

The state is n = N_l in {0..N}; the left side emits one disc at rate F(n) (n -> n-1)
and the right side at rate F(N-n) (n -> n+1), with F from any flux model
(``shared/NOTES.md``, "The two-compartment reduced model"). ``eps = n/N - 1/2``.

Rates and underflow
-------------------
The model gives log F. The kernels use, per state, tables built ONCE in log space:
the total rate R(n) = F(n) + F(N-n) (by logaddexp), the up-probability
F(N-n)/R(n) and the holding time 1/R(n). Time is measured in units of 1/R_max, with
R_max rounded up to a power of two so that converting back is exact; every scaled rate
is then <= 1 and the mean holding time 1/R(n) = exp(log R_max - log R(n)) is computed
from logs, so a rate that underflows in double precision does NOT make its state
absorbing: it makes the state long-lived, as it should. Holding times beyond 1e300
(in units of 1/R_max) are clamped there; such a state is never left within any
representable t_end. A direction whose conditional probability is below 2^-53 is not
resolved (it happens less than once per 10^16 events). A state with R(n) = 0 exactly
(log F = -inf on both sides) would be truly absorbing; the model must not produce one
and ``simulate`` raises if it does.

Methods
-------
``"ssa"``: the exact direct method (one uniform per event, reused for the holding
time). ``"tau-leap"``: Poisson tau-leaping for large N with the error parameter
``tau_error`` (see :func:`leap_lengths`); exact SSA steps are taken in states where a
leap would hold fewer than 10 events.
"""

from dataclasses import dataclass
import math
import time

import numpy as np

from . import _gillespie
from ._seeding import SeedInfo, replica_states
from .validation import positive, real
from .switching import (SwitchingEvents, _check_eps_in, _switch_capacity, hysteresis_threshold,
                        stable_asymmetry, threshold_states)

_LN2 = math.log(2.0)


@dataclass(frozen=True)
class ChainTables:
    """Per-state tables of the chain in scaled time (units of 1/R_max, R_max = 2**scale_exp)."""

    N: int
    scale_exp: int
    a_dn: np.ndarray  # F(n) / R_max
    a_up: np.ndarray  # F(N-n) / R_max
    p_up: np.ndarray  # F(N-n) / R(n)
    hold: np.ndarray  # R_max / R(n), clamped to 1e300

    @property
    def time_scale(self):
        """R_max: a time t corresponds to t * R_max kernel units."""
        return math.ldexp(1.0, self.scale_exp)


def chain_tables(model):
    """Build the per-state rate tables from ``model.log_rates()`` (in log space)."""
    ld, lu = (np.asarray(x, dtype=float) for x in model.log_rates())
    if np.any(np.isnan(ld)) or np.any(np.isnan(lu)) or np.any(ld == np.inf) or np.any(lu == np.inf):
        raise ValueError("model.log_rates() must be finite or -inf")
    lR = np.logaddexp(ld, lu)
    if np.any(lR == -np.inf):
        bad = np.nonzero(lR == -np.inf)[0][:3]
        raise ValueError(f"model has states with zero total rate (absorbing), n = {bad}")
    e = int(math.ceil(lR.max() / _LN2))
    ls = e * _LN2
    with np.errstate(under="ignore", over="ignore"):
        hold = np.minimum(np.exp(ls - lR), _gillespie.HOLD_MAX)
        tabs = ChainTables(model.N, e, np.exp(ld - ls), np.exp(lu - ls), np.exp(lu - lR), hold)
    return tabs


def leap_lengths(tabs, tau_error):
    """Leap length per state (scaled time) for tau-leaping, and the flag of states
    simulated exactly.

    Cao, Gillespie & Petzold (J. Chem. Phys. 124, 044109, 2006) bound the expected
    change and the standard deviation of every reactant population x in a leap by
    max(tau_error x / g, 1), g = 2 here since F(n) grows like n^2 at small n; applied
    to x = n and x = N - n. Near a stable state of a large system this still allows
    leaps longer than the relaxation time (the propensities hardly change in relative
    terms while their difference, the drift, does), which would be unstable; so the
    leap is also bounded by tau_error / lambda(n), lambda = |d(a_up - a_dn)/dn| the
    local relaxation rate. With that bound the scheme is a stable Euler-like step:
    the relative bias of the within-well variance is about tau_error / 2 (tested).
    """
    a_dn, a_up, N = tabs.a_dn, tabs.a_up, tabs.N
    n = np.arange(N + 1, dtype=float)
    drift = a_up - a_dn
    sig2 = a_up + a_dn
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.full(N + 1, np.inf)
        for x in (n, N - n):
            lim = np.maximum(tau_error * x / 2.0, 1.0)
            tau = np.minimum(tau, lim / np.abs(drift))
            tau = np.minimum(tau, lim * lim / sig2)
        lam = np.abs(np.gradient(drift))
        tau = np.minimum(tau, tau_error / lam)
    exact = ~(tau * sig2 >= 10.0)
    tau = np.where(exact, 0.0, tau)
    return tau, exact


@dataclass(frozen=True)
class ChainResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n_samples,)
        Sampling times ``k * dt_sample``.
    eps : ndarray, shape (n_replicas, n_samples)
        eps = n/N - 1/2 at the sampling times.
    N : int
    method : str
    seed : SeedInfo
        The SeedSequence each replica's stream came from.
    events : ndarray, shape (n_replicas,)
        Jumps simulated per replica (for tau-leaping: the sum of the Poisson increments).
    leaps : ndarray, shape (n_replicas,)
        Tau-leaps per replica (zeros for SSA).
    clipped : ndarray
        Leaps whose increment was clipped to [0, N] (tau-leaping only).
    cpu_time : float
        Process CPU time of the kernel call (all threads), seconds.
    wall_time : float
        Wall-clock time of the kernel call, seconds (compilation excluded when the
        kernel was already compiled or cached).
    switching : SwitchingEvents or None
        Entries into the states, recorded at every event (exact times for SSA); None
        when no threshold was given and the model has no asymmetric state.
    """

    t: np.ndarray
    eps: np.ndarray
    N: int
    method: str
    seed: SeedInfo
    events: np.ndarray
    leaps: np.ndarray
    clipped: np.ndarray
    cpu_time: float
    wall_time: float
    switching: object

    @property
    def n(self):
        """Particle number on the left, n = N (eps + 1/2), as integers."""
        return np.rint((self.eps + 0.5) * self.N).astype(np.int64)


def simulate(model, t_end, dt_sample, *, n_replicas=1, n0=None, rng=None, method="ssa",
             eps_in="auto", tau_error=0.03, max_switches=None):
    """Simulate independent replicas of the hopping model.

    Parameters
    ----------
    model : flux model
        Anything with ``.N`` and ``.log_rates()`` (``reduced.models``).
    t_end : float
        Duration, > 0, in the model's time unit (1/F0 for ``SimplifiedFlux``).
    dt_sample : float
        Sampling interval, in (0, t_end]; samples at 0, dt_sample, ... <= t_end.
    n_replicas : int, optional
        Number of independent replicas (>= 1), run in parallel over the cores.
    n0 : int or array_like of int, optional
        Initial n = N_l per replica, in [0, N]; default: the stable state eps* if any
        (the upper one), else N // 2.
    rng : None, int, numpy.random.SeedSequence or numpy.random.Generator
        Source of the replica streams, one child SeedSequence per replica (see
        ``ChainResult.seed``). Results for a given int seed are identical whatever the
        number of threads.
    method : {"ssa", "tau-leap"}
        Exact SSA, or tau-leaping with error parameter ``tau_error`` (for N >~ 1e4).
    eps_in : "auto", float or None
        Hysteresis threshold for the switching events, in (0, 1/2); "auto" uses
        ``switching.hysteresis_threshold(model)``; None records none.
    tau_error : float
        Tau-leaping error parameter in (0, 0.2]: bounds the relative change of the
        populations and the fraction of a relaxation time per leap
        (:func:`leap_lengths`); the within-well variance is biased by about
        +tau_error/2 relative.
    max_switches : int, optional
        Switching entries stored per replica (default: 100000, fewer for many replicas
        so that the buffers stay below 2**22 entries in all) (later ones are counted only).

    Returns
    -------
    ChainResult
    """
    N = model.N
    t_end = positive("t_end", t_end)
    dt_sample = positive("dt_sample", dt_sample)
    if dt_sample > t_end:
        raise ValueError(f"dt_sample must lie in (0, t_end={t_end}], got {dt_sample!r}")
    if isinstance(n_replicas, bool) or int(n_replicas) != n_replicas or n_replicas < 1:
        raise ValueError(f"n_replicas must be an integer >= 1, got {n_replicas!r}")
    n_replicas = int(n_replicas)
    if method not in ("ssa", "tau-leap"):
        raise ValueError(f"method must be 'ssa' or 'tau-leap', got {method!r}")
    tau_error = real("tau_error", tau_error)
    if not 0.0 < tau_error <= 0.2:
        raise ValueError(f"tau_error must lie in (0, 0.2], got {tau_error!r}")
    max_switches = _switch_capacity(max_switches, n_replicas)
    if isinstance(eps_in, str):
        if eps_in != "auto":
            raise ValueError(f"eps_in must be 'auto', None or a float in (0, 1/2), got {eps_in!r}")
        eps_in = hysteresis_threshold(model)
    elif eps_in is not None:
        eps_in = _check_eps_in(eps_in)
    n_lo, n_hi = (-1, N + 1) if eps_in is None else threshold_states(N, eps_in)

    if n0 is None:
        e = stable_asymmetry(model)
        start = N // 2 if e is None else int(round(N * (0.5 + e)))
        n0 = np.full(n_replicas, start, dtype=np.int64)
    else:
        a = np.asarray(n0)
        if a.dtype.kind not in "iu" and not np.all(a == np.round(a)):
            raise ValueError("n0 must hold integers")
        n0 = np.broadcast_to(a.astype(np.int64), (n_replicas,)).copy()
        if np.any(n0 < 0) or np.any(n0 > N):
            raise ValueError(f"n0 must lie in [0, N={N}], got {n0[(n0 < 0) | (n0 > N)][:3]}")

    tabs = chain_tables(model)
    scale = tabs.time_scale
    t_end_s, dt_s = t_end * scale, dt_sample * scale
    if not (math.isfinite(t_end_s) and t_end_s < _gillespie.HOLD_MAX):
        raise ValueError(f"t_end * R_max = {t_end_s:g} exceeds the double range; shorten t_end")
    n_samples = int(math.floor(t_end / dt_sample * (1 + 1e-12))) + 1
    state, seed = replica_states(rng, n_replicas)

    out_n = np.empty((n_replicas, n_samples), dtype=np.int64)
    cap = int(max_switches) if eps_in is not None else 1
    sw_t = np.empty((n_replicas, cap))
    sw_w = np.empty((n_replicas, cap), dtype=np.int8)
    sw_count = np.zeros(n_replicas, dtype=np.int64)
    events = np.zeros(n_replicas, dtype=np.int64)
    leaps = np.zeros(n_replicas, dtype=np.int64)
    clipped = np.zeros(n_replicas, dtype=np.int64)
    c0, w0 = time.process_time(), time.perf_counter()
    if method == "ssa":
        with np.errstate(divide="ignore"):
            inv_up = 1.0 / tabs.p_up
            inv_dn = 1.0 / (1.0 - tabs.p_up)
        _gillespie.ssa(n0, state, tabs.p_up, inv_up, inv_dn, tabs.hold, dt_s, n_samples,
                       n_lo, n_hi, out_n, sw_t, sw_w, sw_count, events)
    else:
        tau, exact = leap_lengths(tabs, tau_error)
        _gillespie.tau_leap(n0, state, tabs.a_dn, tabs.a_up, tau, exact, tabs.p_up, tabs.hold,
                            N, dt_s, n_samples, n_lo, n_hi, out_n, sw_t, sw_w, sw_count,
                            events, leaps, clipped)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0

    switching = None
    if eps_in is not None:
        m = np.minimum(sw_count, cap)
        switching = SwitchingEvents(
            eps_in,
            tuple(sw_t[r, : m[r]] / scale for r in range(n_replicas)),
            tuple(sw_w[r, : m[r]].copy() for r in range(n_replicas)),
            float((n_samples - 1) * dt_sample),
            bool(np.all(sw_count <= cap)),
        )
    return ChainResult(
        t=np.arange(n_samples) * dt_sample,
        eps=out_n / N - 0.5,
        N=N,
        method=method,
        seed=seed,
        events=events,
        leaps=leaps,
        clipped=clipped,
        cpu_time=cpu,
        wall_time=wall,
        switching=switching,
    )
