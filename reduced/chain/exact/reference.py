"""The exact value each estimator of ``reduced.core.estimators`` estimates: the chain's
(``of="chain"``, for the Gillespie simulation) or its Fokker-Planck diffusion's
(``of="diffusion"``, for the Langevin integrators). A method's error against its own
model is then its numerical error (bias plus sampling), and the difference between the
two exact values is the error of the diffusion approximation itself (docs/physics.md,
'The Langevin equation').
"""

import math

import numpy as np

from reduced.core.estimators import ESTIMATORS
from reduced.core.switching import threshold_counts
from reduced.core.validation import choice, flux_model, real

from .asymptotics import fixed_points, linear_noise_variance
from .birth_death import mfpt, stationary_moments, well_moments
from .fokker_planck import fp_log_stationary_density, fp_mfpt

FP_GRID = 20001  # uniform points of the Fokker-Planck moment quadrature on [-1/2, 1/2]
WELL_POINTS = 4001  # extra points across each stable state ...
WELL_WIDTHS = 30  # ... spanning +-30 linear-noise standard deviations
THEORIES = ("chain", "diffusion")


def _fp_grid(model, n):
    """Uniform grid on [-1/2, 1/2] plus WELL_POINTS points across +-WELL_WIDTHS
    linear-noise standard deviations of every stable state: at large mu and N the wells
    are far narrower than any uniform grid (mu = 20, N = 1e6: std ~ 5e-6, 5e-5 from the
    wall)."""
    pts = [np.linspace(-0.5, 0.5, n)]
    for p in fixed_points(model):
        if p.stable:
            try:
                sd = math.sqrt(linear_noise_variance(model, p.eps))
            except (FloatingPointError, ValueError):  # marginal: the uniform grid resolves a broad law
                continue
            pts.append(np.clip(np.linspace(p.eps - WELL_WIDTHS * sd, p.eps + WELL_WIDTHS * sd, WELL_POINTS),
                               -0.5, 0.5))
    return np.unique(np.concatenate(pts))


def _fp_moment(model, name, n=FP_GRID):
    e = _fp_grid(model, n)
    lp = fp_log_stationary_density(model, e)
    if name == "well_std":
        e, lp = e[e > 0], lp[e > 0]
    # trapezoid weights on the (non-uniform) grid
    d = np.diff(e)
    w = np.exp(lp - lp.max()) * np.concatenate([[d[0]], d[:-1] + d[1:], [d[-1]]]) / 2
    w /= w.sum()
    if name in ("well_std", "std"):
        m = w @ e
        return float(np.sqrt(w @ (e - m) ** 2))
    return float(w @ (e * e)) if name == "second_moment" else float(w @ np.abs(e))


def exact_value(model, name, *, of="chain", eps_in=None):
    """The exact value of estimator ``name``.

    Parameters
    ----------
    model : flux model
    name : {"well_std", "std", "second_moment", "mean_abs", "mfpt"}
    of : {"chain", "diffusion"}
        The chain's value (for the Gillespie simulation) or its diffusion
        approximation's (Fokker-Planck; for the Langevin integrators).
    eps_in : float, optional
        The hysteresis threshold, in (0, 1/2); required for "mfpt".

    Returns
    -------
    float
    """
    flux_model("model", model)
    name = choice("name", name, ESTIMATORS)
    of = choice("of", of, THEORIES)
    if name == "mfpt":
        if eps_in is None:
            raise ValueError("eps_in is required for the mfpt estimator")
        eps_in = real("eps_in", eps_in, lo=0.0, hi=0.5, lo_open=True, hi_open=True)
        if of == "chain":
            lo, hi = threshold_counts(model.N, eps_in)
            return mfpt(model, hi, lo)
        return fp_mfpt(model, eps_in, -eps_in)
    if of == "chain":
        if name == "well_std":
            return well_moments(model, +1, split="halves").std
        m = stationary_moments(model)
        if name == "std":  # the law is mirror-symmetric, pi(n) = pi(N - n): <eps> = 0
            return math.sqrt(m.second)
        return m.second if name == "second_moment" else m.mean_abs
    return _fp_moment(model, name)


__all__ = ["exact_value", "THEORIES"]
