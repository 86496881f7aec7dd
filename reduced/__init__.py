"""reduced: the hydrodynamic theory of the granular Maxwell's demon (Eggers, PRL 83, 5322,
1999) and its reduced stochastic models (docs/physics.md).

One folder per layer; a layer imports only those below it (docs/architecture.md):

``core``
    Parameters (:class:`System`), argument checks, random streams, what a run records,
    switching entries, estimators with their errors, the disk cache.
``theory``
    Column profiles (``profile``), the registry of column theories (``registry``), the
    slit flux and its tables (``flux``), flux models (``models``), the two-compartment
    bifurcation (``bifurcation``), granular hydrodynamics (``granular``).
``chain``
    The hopping chain and its diffusion: Gillespie and tau-leaping (``gillespie``),
    Langevin integrators (``langevin``), exact and asymptotic references (``exact``).
``rare``
    Forward flux sampling (``splitting``, ``dynamics``, ``direct``), weighted ensembles
    (``weighted_ensemble``).
``compartments``
    K compartments, built on the layers above.

The names of the user guide are importable from here (``from reduced import
solve_profile``); they are loaded on first use, so ``import reduced`` stays cheap.
``from reduced import exact, gillespie, langevin, compartments`` gives the modules.
"""

import importlib
import time

from .core.compat import alias_modules
from .core.system import System

IMPORTED_AT = time.time()  # when this process began to run our code: analysis.stages caches nothing edited since

# name -> module that holds it (loaded on first use)
_EXPORTS = {
    **dict.fromkeys(["eps_of_count", "nearest_count", "count_at_least", "count_at_most"], "reduced.core.system"),
    **dict.fromkeys(["SwitchingEvents", "switching_entries", "residence_times", "threshold_counts", "FirstPassage",
                     "Residences", "residences", "residences_of", "ResidenceMFPT", "mean_first_passage_time",
                     "survival_function", "switching_times", "threshold_states"], "reduced.core.switching"),
    **dict.fromkeys(["batch_means", "integrated_time", "IntegratedTime", "jackknife_error", "mfpt_estimate"],
                    "reduced.core.estimators"),
    **dict.fromkeys(["Profile", "ProfileError", "solve_profile", "ConstantTemperatureProfile",
                     "constant_temperature_profile"], "reduced.theory.profile"),
    **dict.fromkeys(["slit_flux", "log_slit_flux", "FluxTable", "flux_table", "HydroFlux"], "reduced.theory.flux"),
    **dict.fromkeys(["FluxModel", "SimplifiedFlux", "TabulatedFlux"], "reduced.theory.models"),
    **dict.fromkeys(["bifurcation_diagram", "critical_height", "simplified_root", "eps_leading_order"],
                    "reduced.theory.bifurcation"),
    **dict.fromkeys(["stable_asymmetry", "hysteresis_threshold"], "reduced.chain.exact.asymptotics"),
    "exact_value": "reduced.chain.exact.reference",
    **dict.fromkeys(["splitting_mfpt", "SplittingResult", "direct_mfpt", "DirectResult", "ChainDynamics",
                     "LangevinDynamics", "Dynamics"], "reduced.rare"),
    **dict.fromkeys(["run_ensemble", "EnsembleResult"], "reduced.rare.weighted_ensemble"),
}
# module names reachable as attributes: ``from reduced import exact``
_MODULES = {
    "core": "reduced.core", "theory": "reduced.theory", "chain": "reduced.chain", "rare": "reduced.rare",
    "compartments": "reduced.compartments", "exact": "reduced.chain.exact", "gillespie": "reduced.chain.gillespie",
    "langevin": "reduced.chain.langevin", "granular": "reduced.theory.granular",
}

# where the modules of the flat layout went (they still import, with a DeprecationWarning)
MOVED = {
    "reduced.system": ("reduced.core.system",),
    "reduced.validation": ("reduced.core.validation",),
    "reduced.cache": ("reduced.core.cache",),
    "reduced.recording": ("reduced.core.recording",),
    "reduced.switching": ("reduced.core.switching", "reduced.chain.exact.asymptotics"),
    "reduced.estimators": ("reduced.core.estimators", "reduced.chain.exact.reference"),
    "reduced.hydro": ("reduced.theory.profile",),
    "reduced.theories": ("reduced.theory.registry",),
    "reduced.flux": ("reduced.theory.flux",),
    "reduced.models": ("reduced.theory.models",),
    "reduced.bifurcation": ("reduced.theory.bifurcation",),
    "reduced.granular": ("reduced.theory.granular",),
    "reduced.gillespie": ("reduced.chain.gillespie",),
    "reduced.langevin": ("reduced.chain.langevin",),
    "reduced.exact": ("reduced.chain.exact",),
    "reduced.splitting": ("reduced.rare",),
    "reduced.ensemble": ("reduced.rare.weighted_ensemble",),
    "reduced.compartments.bifurcation": ("reduced.compartments.branches",),
    "reduced.compartments.simulate": ("reduced.compartments.gillespie",),
    "reduced.compartments.splitting": ("reduced.compartments.dynamics",),
}
alias_modules(MOVED)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    elif name in _MODULES:
        value = importlib.import_module(_MODULES[name])
    else:
        raise AttributeError(f"module 'reduced' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS) | set(_MODULES))


__all__ = ["System", *_EXPORTS]
