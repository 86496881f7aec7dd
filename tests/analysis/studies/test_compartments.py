"""The K-compartment scenes (quick variants) against the mean-field theory's limits."""

import math

import numpy as np
import pandas as pd
import pytest

from reduced.compartments import saddle_node_mu


def test_compartments_scene(quick_scene):
    out = quick_scene("compartments")
    summary = pd.read_csv(out / "compartments_summary.csv")
    assert (summary.uniform_instability == summary.K ** 2).all()
    states = pd.read_csv(out / "compartments_states.csv")
    for K, g in states.groupby("K"):
        one = g[(g.peaks == 1) & g.stable]
        # stable clusters exist only beyond the saddle-node (the pitchfork mu = 4 for K = 2)
        assert one.mu.min() >= (saddle_node_mu(K) if K > 2 else 4.0) - 1e-12
        uni = g[g.peaks == 0]
        assert (uni.stable == (uni.mu < K * K)).all()
    law = pd.read_csv(out / "compartments_law.csv")
    for mu, g in law.groupby("mu"):
        assert g.probability.sum() == pytest.approx(1.0, abs=1e-12)
        top = g.fraction.to_numpy()[np.argmax(g.probability.to_numpy())]
        # below mu_sn(3) = 6.55 the law peaks near the uniform 1/3, far above it near 1
        assert (top < 0.5) if mu < saddle_node_mu(3) else (top > 0.9)
    assert (out / "compartments_bifurcation.png").stat().st_size > 0


def test_collapse_scene(quick_scene):
    out = quick_scene("collapse")
    mf = pd.read_csv(out / "collapse_meanfield.csv").sort_values("distance")
    # the bottleneck law is the small-distance limit of the mean-field life time
    assert mf.ratio.iloc[0] == pytest.approx(1.0, abs=0.01)
    assert np.all(np.diff(mf.lifetime) < 0)  # longer the closer to the fold
    chain = pd.read_csv(out / "collapse_chain.csv")
    near = chain[chain.distance == mf.distance.min()]
    # noise shortens the lingering near the fold ...
    assert (near.lifetime < mf.lifetime.iloc[0]).all()
    # ... and the chain approaches mean field as N grows, away from it
    far_d = mf.distance.max()
    far = chain[chain.distance == far_d].sort_values("N")
    gap = np.abs(far.lifetime / mf.lifetime.iloc[-1] - 1)
    assert np.all(np.diff(gap) < 0)
    assert (chain.residual < 1e-10).all() and math.isfinite(chain.lifetime.max())
