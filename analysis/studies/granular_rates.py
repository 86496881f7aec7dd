"""Stage of the granular rates: the coupled granular hydrodynamics' flux F(N_l, N_r) of
the [discs] box at each height of its sweep (``reduced.theory.granular``, theory "granular";
one coupled table of N/2 + 1 solves per height, cached on disk by ``reduced.core.cache``)."""

import time

from reduced.theory.flux import HydroFlux

from ..stages import stage
from .discs import disc_settings, run_system


def granular_models(settings):
    """The coupled granular flux model at each height of the sweep (from the disk cache
    once computed)."""
    d = disc_settings(settings)
    s = run_system(settings)
    return [HydroFlux(s, d["N"], h, theory="granular") for h in d["hs"]]


@stage("granular_rates", reads=("system", "discs.N", "discs.W", "discs.h", "discs.hs"))
def _granular_rates(settings, deps, ctx):
    d = disc_settings(settings)
    c0 = time.process_time()
    models = granular_models(settings)
    return {"log_flux": {h: m.coupled_model.log_flux for h, m in zip(d["hs"], models)},
            "info": {h: m.coupled_model.info for h, m in zip(d["hs"], models)}, "N": d["N"],
            "cpu_time": time.process_time() - c0}
