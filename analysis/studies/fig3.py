"""Stage of the paper's Fig. 3 beyond the theory: the exact hopping chain with
hydrodynamic rates at many heights (its <|eps|>, Binder cumulant and within-state std),
beside the disc sweep (``analysis.studies.discs``)."""

import numpy as np
import pandas as pd

from reduced import exact

from ..stages import stage
from .disc_statistics import binder_crossing, hydro_models
from .discs import disc_settings, run_system


def hopping_table(s, N, hs):
    """Exact stationary statistics of the hopping chain with hydrodynamic rates at each h."""
    rows = []
    for h, model in zip(hs, hydro_models(s, N, hs)):
        m = exact.stationary_moments(model)
        w = exact.well_moments(model, split="halves")
        rows.append(dict(h=h, mean_abs=m.mean_abs, binder=m.binder, std_within=w.std))
    return pd.DataFrame(rows)


@stage("hopping_sweep", reads=("system", "discs"), needs=("bifurcation_full",))
def _hopping_sweep(settings, deps, ctx):
    d = disc_settings(settings)
    hc = deps["bifurcation_full"]["h_c"]
    hs = np.unique(np.concatenate([np.linspace(0.5 * hc, 2.0 * hc, 61), d["hs"]]))
    table = hopping_table(run_system(settings), d["N"], hs)
    return {"table": table, "h_c": binder_crossing(table.h, table.binder)}

