"""Stage of the three-way cross-check: the discs against the hopping chain (hydrodynamic
and measured flux) and the Langevin equation, in <|eps|>, the within-state std and the
integrated autocorrelation time.

For the chain fed by the flux measured in the same runs, agreement in the static moments
is nearly an identity (the occupation times of any birth-death path satisfy detailed
balance with its own jump rates), so the test of the Markov assumption (uncorrelated
slit passages) is dynamic: the discs' integrated autocorrelation time over the chain's.
"""

import math

import numpy as np
import pandas as pd

from reduced import exact
from reduced.estimators import exact_value

from ..stages import stage
from .disc_statistics import hydro_models, measured_flux, window_chain_statistics
from .discs import by_height, disc_settings, run_system


def _model_rows(h, st, hydro, meas):
    """(model name, <|eps|>, std, tau_int) of each reduced model at one height; the std
    and tau follow the discs' definition (|eps| when the runs sit in one state)."""
    folded = bool(st.folded)
    ex = exact.stationary_moments(hydro)
    hop_std = exact.well_moments(hydro, split="halves").std if folded else math.sqrt(ex.second)
    fp_mean = exact_value(hydro, "mean_abs", of="diffusion")
    fp_std = exact_value(hydro, "well_std", of="diffusion") if folded else \
        math.sqrt(exact_value(hydro, "second_moment", of="diffusion"))
    meas_std = meas["std_abs"] if folded else meas["rms"]
    meas_tau = meas["tau_abs"] if folded else meas["tau_eps"]
    hyd_tau = exact.integrated_autocorrelation_time(hydro, "abs_eps" if folded else "eps")
    return [("hopping, hydrodynamic flux (exact)", ex.mean_abs, hop_std, hyd_tau),
            ("hopping, measured flux (exact, window)", meas["mean_abs"], meas_std, meas_tau),
            ("Langevin, hydrodynamic flux (Fokker-Planck)", fp_mean, fp_std, np.nan)]


@stage("crosscheck", reads=("system", "discs"), needs=("disc_sweep",))
def _crosscheck(settings, deps, ctx):
    disc = deps["disc_sweep"]
    d = disc_settings(settings)
    s = run_system(settings)
    N = d["N"]
    rows = []
    groups = by_height(disc["runs"], d["hs"], d["n_replicas"])
    for i, (h, hydro) in enumerate(zip(d["hs"], hydro_models(s, N, d["hs"]))):
        st = disc["table"].iloc[i]
        meas = window_chain_statistics(measured_flux(groups[i]), N)
        for name, m_abs, sd, tau in _model_rows(h, st, hydro, meas):
            rows.append(dict(h=h, model=name, disc_tau_int=st.tau_int, model_tau_int=tau,
                             tau_ratio=st.tau_int / tau, tau_ratio_rel_se=st.tau_int_rel_se,
                             disc_mean_abs=st.mean_abs, disc_mean_abs_se=st.mean_abs_se,
                             model_mean_abs=m_abs, diff_mean_abs=st.mean_abs - m_abs,
                             z_mean_abs=(st.mean_abs - m_abs) / st.mean_abs_se,
                             disc_std=st.std_within, disc_std_se=st.std_within_se, model_std=sd,
                             diff_std=st.std_within - sd, z_std=(st.std_within - sd) / st.std_within_se))
    return pd.DataFrame(rows)
