"""The exact value of every estimator (reduced.chain.exact.reference): the chain's and the
diffusion's agree where the barrier is small, and simulations agree with their own
model's value within a stated number of standard errors."""

import numpy as np
import pytest

from analysis.work_precision import error_vs_time
from reduced.chain.exact.reference import exact_value
from reduced.theory.models import SimplifiedFlux


def test_exact_values_of_chain_and_diffusion_agree_where_the_barrier_is_small():
    m = SimplifiedFlux(400, 4.5)
    for name in ("second_moment", "mean_abs", "well_std"):
        assert exact_value(m, name, of="diffusion") == pytest.approx(exact_value(m, name), rel=0.01)


def test_simulated_estimates_agree_with_their_exact_values():
    """Frequent switching (N = 30, mu = 5): SSA against the chain, EM at small dt against
    the diffusion, within 3 standard errors (fixed seeds)."""
    m = SimplifiedFlux(30, 5.0)
    for est, dt_s in (("second_moment", 0.5), ("mfpt", 0.1)):
        df = error_vs_time(m, est, [("ssa", None, 4e4), ("em", 1e-3, 2e4)], dt_sample=dt_s, seed=5)
        assert np.all(np.abs(df.z) < 3), df[["method", "estimate", "se", "exact_own", "z"]]
    # the diffusion's own MFPT between the thresholds is shorter than the chain's (its barrier
    # dS_FP < dS: docs/physics.md, 'Switching')
    assert df.exact_own.iloc[1] < df.exact_chain.iloc[1]


def test_unknown_estimator():
    with pytest.raises(ValueError, match="name"):
        exact_value(SimplifiedFlux(10, 5.0), "kurtosis")
