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


def test_well_std_of_switching_and_of_split_replicas_against_the_exact_law():
    """Issue 24: well_std is the spread within a state, both states folded onto one
    (the law of |eps| is that of eps in the upper half, ``well_moments(split="halves")``).
    A chain that switches often (N = 30, mu = 5) agrees with the exact value within 4
    SE, from its samples and from its summary; the std of eps about 0 (what a switching
    run gave before) is many SE away. Two replicas of a deep bistable chain (N = 1e4,
    mu = 8), one in each state and never switching, give the exact value too, and the
    summary the samples' value to rounding (no cancellation between the wells)."""
    from reduced.chain import gillespie
    from reduced.core import recording
    from reduced.core.estimators import batch_means

    m = SimplifiedFlux(30, 5.0)
    exact = exact_value(m, "well_std")
    hist = recording.Histogram(n_blocks=20, discard=20)
    full, red = (gillespie.simulate(m, 2e4, 0.5, n_replicas=2, rng=6, record=rec, progress=False)
                 for rec in ("samples", hist))
    assert sum(len(t) for t in full.switching.t) > 100  # it does switch
    est, se = batch_means(full.eps, "well_std", n_batches=20, discard=20)
    assert abs(est - exact) < 4 * se, (est, se, exact)
    np.testing.assert_allclose(batch_means(red.summary, "well_std"), (est, se), rtol=1e-10)
    assert batch_means(full.eps, "std", n_batches=20, discard=20)[0] > exact + 10 * se

    deep = SimplifiedFlux(10_000, 8.0)  # eps* = 0.4788, std 1.1e-3, relaxation time 2.8e-3
    exact = exact_value(deep, "well_std")
    n0 = [9788, 212]  # the two stable states
    runs = {rec: gillespie.simulate(deep, 1.1, 2.8e-3, n_replicas=2, n0=n0, rng=3, eps_in=None, record=rec,
                                    progress=False) for rec in ("samples", hist)}
    assert runs["samples"].eps[0].min() > 0 > runs["samples"].eps[1].max()
    a = batch_means(runs["samples"].eps, "well_std", n_batches=20, discard=20)
    b = batch_means(runs[hist].summary, "well_std")
    np.testing.assert_allclose(b, a, rtol=1e-8)
    assert abs(a[0] - exact) < 4 * a[1], (a, exact)
