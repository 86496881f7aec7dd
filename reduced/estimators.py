"""Estimators of the stationary and switching statistics from trajectories, each with
its sampling error, and the exact value each one estimates.

Estimators (``ESTIMATORS``):

- ``"well_std"``: std of eps within the upper state (runs started there and staying
  there: far from the pitchfork, or N large);
- ``"second_moment"``: the stationary <eps^2> (both states; needs frequent switching);
- ``"mean_abs"``: the stationary <|eps|>;
- ``"mfpt"``: the mean residence time between hysteresis entries, i.e. the mean
  first-passage time from +eps_in to -eps_in (``reduced.switching``).

Sampling errors are batch means: the samples of each replica are cut into ``n_batches``
contiguous blocks along time, the estimator is evaluated on each block pooled over
replicas, and the standard error is the blocks' standard deviation over
``sqrt(n_batches)``; blocks much longer than the autocorrelation time make it honest.
For the MFPT, residence times are independent and the error is their standard
deviation over the square root of their number.

Exact values: the chain's (``exact_value(..., model="chain")``, for the Gillespie
simulation) or the Fokker-Planck diffusion's (``model="diffusion"``, for the Langevin
integrators), so that a method's error against its own model is its numerical error
(bias plus sampling), and the difference between the two exact values is the error of
the diffusion approximation itself.
"""

import math

import numpy as np

from . import exact
from .switching import mean_first_passage_time, residence_times, threshold_states

ESTIMATORS = ("well_std", "second_moment", "mean_abs", "mfpt")


def _check_estimator(name):
    if name not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {ESTIMATORS}, got {name!r}")


def _per_block(name, x):
    if name == "well_std":
        return float(x.std())
    if name == "second_moment":
        return float(np.mean(x * x))
    return float(np.mean(np.abs(x)))


def batch_means(eps, name, n_batches=20, discard=0):
    """(estimate, standard error) of a stationary estimator from ``eps`` of shape
    (n_replicas, n_samples), dropping the first ``discard`` samples of each replica."""
    _check_estimator(name)
    if name == "mfpt":
        raise ValueError("use mfpt_estimate for the mfpt estimator")
    x = np.atleast_2d(np.asarray(eps, dtype=float))[:, discard:]
    if x.shape[1] < 2 * n_batches:
        raise ValueError(f"need at least {2 * n_batches} samples per replica, got {x.shape[1]}")
    blocks = np.array([_per_block(name, b) for b in np.array_split(x, n_batches, axis=1)])
    return _per_block(name, x), float(blocks.std(ddof=1) / math.sqrt(n_batches))


def mfpt_estimate(switching):
    """(mean residence time, standard error, count) from a result's switching events."""
    times = np.concatenate([residence_times(switching, state=s) for s in (1, -1)])
    fp = mean_first_passage_time(times)
    return fp.mean, fp.stderr, fp.count


def _fp_grid(model, n):
    """Uniform grid on [-1/2, 1/2] plus 4001 points across +-30 linear-noise standard
    deviations of every stable state: at large mu and N the wells are far narrower than
    any uniform grid (mu = 20, N = 1e6: std ~ 5e-6, 5e-5 from the wall)."""
    pts = [np.linspace(-0.5, 0.5, n)]
    for p in exact.fixed_points(model):
        if p.stable:
            try:
                sd = math.sqrt(exact.linear_noise_variance(model, p.eps))
            except FloatingPointError:  # marginal: the uniform grid resolves a broad law
                continue
            pts.append(np.clip(np.linspace(p.eps - 30 * sd, p.eps + 30 * sd, 4001), -0.5, 0.5))
    return np.unique(np.concatenate(pts))


def _fp_moment(model, name, n=20001):
    e = _fp_grid(model, n)
    lp = exact.fp_log_stationary_density(model, e)
    if name == "well_std":
        e, lp = e[e > 0], lp[e > 0]
    # trapezoid weights on the (non-uniform) grid
    d = np.diff(e)
    w = np.exp(lp - lp.max()) * np.concatenate([[d[0]], d[:-1] + d[1:], [d[-1]]]) / 2
    w /= w.sum()
    if name == "well_std":
        m = w @ e
        return float(np.sqrt(w @ (e - m) ** 2))
    return float(w @ (e * e)) if name == "second_moment" else float(w @ np.abs(e))


def exact_value(model, name, *, of="chain", eps_in=None):
    """The exact value of estimator ``name`` for the chain (``of="chain"``) or for its
    diffusion approximation (``of="diffusion"``). ``eps_in`` is needed for "mfpt"."""
    _check_estimator(name)
    if of not in ("chain", "diffusion"):
        raise ValueError(f"of must be 'chain' or 'diffusion', got {of!r}")
    if name == "mfpt":
        if eps_in is None:
            raise ValueError("eps_in is required for the mfpt estimator")
        if of == "chain":
            lo, hi = threshold_states(model.N, eps_in)
            return exact.mfpt(model, hi, lo)
        return exact.fp_mfpt(model, eps_in, -eps_in)
    if of == "chain":
        if name == "well_std":
            return exact.well_moments(model, +1, split="halves").std
        m = exact.stationary_moments(model)
        return m.second if name == "second_moment" else m.mean_abs
    return _fp_moment(model, name)
