"""The default job: the theory of the paper's Figs. 2 and 3 at its parameters.

Writes ``profiles.csv`` (n, T of the full theory and of eq. const for N = 320 in a column
of width 1.6), ``bifurcation.csv`` (every stationary state against h for Nbar = 225, full
and simplified theory), ``critical.csv``, the two figures and ``report.md``.
"""

from pathlib import Path
import time

import numpy as np
import pandas as pd

from reduced import System
from reduced.bifurcation import bifurcation_diagram, critical_height
from reduced.hydro import constant_temperature_profile, solve_profile

from .figures import bifurcation_figure, default_heights, profiles_figure
from .report import save_figure, write_report

FIG2_N, FIG3_N = 320, 360


def run(out, *, quick=False, system=None):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    system = System() if system is None else system
    timings = {}

    t = time.perf_counter()
    nbar2 = FIG2_N / system.W
    full, const = solve_profile(system, nbar2), constant_temperature_profile(system, nbar2)
    z = np.linspace(0.0, 1.5, 151)
    prof = pd.DataFrame({"z": z, "n_full": full.n(z), "T_full": full.T(z),
                         "n_const": const.n(z), "T_const": const.T(z)})
    prof.to_csv(out / "profiles.csv", index=False)
    save_figure(profiles_figure(system, nbar2, z_max=1.5), out, "fig2_profiles")
    timings["profiles (Fig. 2)"] = time.perf_counter() - t

    t = time.perf_counter()
    nbar3 = FIG3_N / system.W
    hs = default_heights(system, nbar3, n=20 if quick else 60)
    diag = pd.concat([bifurcation_diagram(system, nbar3, hs, theory=th) for th in ("full", "simplified")],
                     ignore_index=True)
    diag.to_csv(out / "bifurcation.csv", index=False)
    crit = pd.DataFrame({"theory": ["full", "simplified"],
                         "h_c": [critical_height(system, nbar3, theory=th) for th in ("full", "simplified")]})
    crit["mu_c"] = [system.mu(h, nbar3) for h in crit.h_c]
    crit.to_csv(out / "critical.csv", index=False)
    save_figure(bifurcation_figure(system, nbar3, hs, full=diag[diag.theory == "full"],
                                   simplified=diag[diag.theory == "simplified"]), out, "fig3_bifurcation")
    timings["bifurcation (Fig. 3)"] = time.perf_counter() - t

    text2 = (f"Column of N = {FIG2_N} discs, width {system.W} (Nbar = {nbar2:g}): full theory "
             f"T(0) = {full.T0:.4f}, T_top = {full.T_top:.4f}; constant-T solution T_inf = {const.T0:.4f}. "
             f"Balance residuals: mass {full.mass_residual:.1e}, energy {full.energy_residual:.1e}.")
    text3 = (f"Nbar = {nbar3:g}. Critical heights: "
             + ", ".join(f"{r.theory} h_c = {r.h_c:.4f} (mu_c = {r.mu_c:.3f})" for r in crit.itertuples())
             + f". Largest flux-balance residual |ln F_l - ln F_r|: {diag.residual.max():.1e}.")
    write_report(out, "sanddemon: default scene", [("Profiles (paper Fig. 2)", text2),
                                                    ("Bifurcation (paper Fig. 3)", text3)],
                 system.params(), timings)
    return {"profiles": prof, "bifurcation": diag, "critical": crit, "timings": timings}
