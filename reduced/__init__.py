"""reduced: the hydrodynamic theory of the granular Maxwell's demon (Eggers, PRL 83, 5322,
1999) and its reduced stochastic models (docs/physics.md).

Theory: ``system`` (the parameters, :class:`System`, and the eps/count conversions),
``hydro`` (column profiles), ``theories`` (the registry of column theories by name),
``flux`` (slit flux, flux tables, ``HydroFlux``), ``models`` (the flux-model interface
and ``SimplifiedFlux``, ``TabulatedFlux``), ``bifurcation`` (stationary states, critical
height), ``exact`` (exact and asymptotic results for the chain and its diffusion),
``cache`` (the flux-table disk cache), ``validation`` (argument checks).
Chain models: ``gillespie``, ``langevin``, ``switching``, ``estimators``.
Rare events: ``splitting``.
"""

import time

_IMPORTED_AT = time.time()  # when this process began to run our code: analysis.stages caches nothing edited since

from .system import System  # noqa: E402

__all__ = ["System"]
