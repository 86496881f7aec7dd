"""Small helpers shared by the fluctuation studies (variance, switching, critical,
work-precision, stiff)."""

import numpy as np

from reduced.chain import exact


def relaxation_time(model):
    """Linear relaxation time 1/|a'(eps*)| at the stable state eps* >= 0 (the asymmetric
    one above the pitchfork, eps = 0 below it).

    From the linear-noise variance ``var = b^2(eps*) / (2 |a'(eps*)|)``
    (``reduced.chain.exact.linear_noise_variance``): ``|a'| = b^2 / (2 var)``.
    """
    stable = [p for p in exact.fixed_points(model) if p.stable and p.eps >= 0]
    e = stable[-1].eps
    var = exact.linear_noise_variance(model, e)
    b2 = float(exact.noise_squared(model, np.array([e]))[0])
    return 2.0 * var / b2, e


def per_particle_hop_rate(model):
    """Rate at which one disc of a half-full compartment hops: F(N/2) / (N/2), the
    natural microscopic clock of the chain (``model.log_rate`` in the model's units)."""
    N = model.N
    return float(np.exp(model.log_rate(np.array([N / 2.0]))[0])) / (N / 2.0)
