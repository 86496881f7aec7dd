"""The 2 SE band of measured rates in the flux figure (analysis.outputs.discs)."""

import numpy as np
import pandas as pd

from analysis.outputs.discs import _log_band


def test_band_is_the_error_of_log_f_and_breaks_at_unvisited_occupations():
    # free runs in two states: occupations 10-12 and 40-41, one rate as uncertain as itself
    r = pd.DataFrame({"N_side": [10, 11, 12, 40, 41], "F": [1.0, 2.0, 4.0, 0.5, 0.1],
                      "F_err": [0.1, 0.2, 4.0, 0.05, 0.01]})
    n, lo, hi = _log_band(r)
    assert np.array_equal(np.isnan(n), [False, False, False, True, False, False])
    ok = ~np.isnan(n)
    F = r.F.to_numpy()
    w = 2 * r.F_err.to_numpy() / F
    assert np.allclose(lo[ok], F * np.exp(-w)) and np.allclose(hi[ok], F * np.exp(w))
    assert np.all(lo[ok] > 0)              # F - 2 SE would be -4 at n = 12
    assert np.allclose(np.sqrt(lo[ok] * hi[ok]), F)   # symmetric in ln F about the rate
