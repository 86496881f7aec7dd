"""Exact and asymptotic references for the two-compartment birth-death chain and its Ito
diffusion (Eggers, PRL 83, 5322 (1999); docs/physics.md, 'The chain').

The chain: n = n_left in {0..N}, n -> n-1 at rate W-(n) = F(n), n -> n+1 at rate
W+(n) = F(N-n), with ``eps = n/N - 1/2``. Only the flux-model interface is used
(``model.N``, ``model.log_rate``, ``model.log_rates``), so any model works.

Everything is computed in log space: at large mu the rates span hundreds of orders of
magnitude and mean first-passage times exceed 1e300. Functions returning a plain value raise
``FloatingPointError`` rather than return ``inf``; use the ``log_`` twin then.

The diffusion functions evaluate ``log_rate`` at real n all the way down to n -> 0 (the
reflecting walls eps = +-1/2); a model must be defined there (``TabulatedFlux`` data
starting at n = 1 is: it continues as F ~ n^2 below its first point).

Symmetry used throughout: W+(n) = W-(N-n) for every model, so pi(n) = pi(N-n), the
drift a(eps) is odd, b^2(eps) is even, and the saddle of the bistable state is eps = 0.

Contents, by module
-------------------
``chain`` (exact): ``log_stationary_distribution``, ``stationary_distribution``,
``StationaryMoments``, ``stationary_moments``, ``WellMoments``, ``well_moments``,
``log_mfpt``, ``mfpt``, ``passage_counts`` (the chain's states are counts n_left; its
mean first-passage times take counts or, like the diffusion's, eps).
``fokker_planck`` (the diffusion, by quadrature): ``drift``, ``noise_squared``,
``fp_log_stationary_density``, ``fp_stationary_density``, ``log_fp_mfpt``, ``fp_mfpt``
(the quadrature engine is the private ``_quadrature``).
``asymptotics``: ``FixedPoint``, ``fixed_points``, ``linear_noise_variance`` (and its
``NotStableError``),
``leading_order_variance``, ``paper_std``, ``wkb_barrier``, ``fp_barrier``,
``log_kramers_mfpt``, ``kramers_mfpt``.
``autocorrelation``: ``birth_death_autocorrelation_time``,
``integrated_autocorrelation_time``, ``increment_variance_ratio``.
``critical`` (the law at mu = 4): ``C_QUARTIC``, ``X2_LIMIT``, ``X4_LIMIT``,
``BINDER_LIMIT`` (the Binder cumulant's critical value).
"""

from .asymptotics import (
    FixedPoint,
    NotStableError,
    fixed_points,
    fp_barrier,
    kramers_mfpt,
    leading_order_variance,
    linear_noise_variance,
    log_kramers_mfpt,
    paper_std,
    wkb_barrier,
)
from .autocorrelation import birth_death_autocorrelation_time, increment_variance_ratio, integrated_autocorrelation_time
from .birth_death import (
    StationaryMoments,
    WellMoments,
    log_mfpt,
    log_stationary_distribution,
    mfpt,
    passage_counts,
    stationary_distribution,
    stationary_moments,
    well_moments,
)
from .critical import BINDER_LIMIT, C_QUARTIC, X2_LIMIT, X4_LIMIT
from .fokker_planck import drift, fp_log_stationary_density, fp_mfpt, fp_stationary_density, log_fp_mfpt, noise_squared

__all__ = [
    "log_stationary_distribution", "stationary_distribution", "StationaryMoments",
    "stationary_moments", "WellMoments", "well_moments", "log_mfpt", "mfpt", "passage_counts",
    "drift", "noise_squared", "fp_log_stationary_density", "fp_stationary_density",
    "log_fp_mfpt", "fp_mfpt", "FixedPoint", "NotStableError", "fixed_points", "linear_noise_variance",
    "leading_order_variance", "paper_std", "wkb_barrier", "fp_barrier",
    "log_kramers_mfpt", "kramers_mfpt",
    "birth_death_autocorrelation_time", "integrated_autocorrelation_time", "increment_variance_ratio",
    "C_QUARTIC", "X2_LIMIT", "X4_LIMIT", "BINDER_LIMIT",
]
