"""The theory layer: one vibrated column, the slit flux, flux models and the
two-compartment bifurcation (paper eqs. equ, Q, bound, const, stat, mu).

``profile``
    Profiles n(z), T(z) of the paper's full and constant-temperature theories.
``registry``
    The column theories by name (``"full"``, ``"simplified"``, ``"granular"``).
``flux``
    The effusion flux through the slit, cached flux tables, :class:`HydroFlux`.
``models``
    The flux-model interface of the chain and the simplified and tabulated models.
``bifurcation``
    Stationary states of two compartments and the critical height.
``granular``
    Granular hydrodynamics: equation of state, transport, coupled columns.
"""

from .models import FluxModel, SimplifiedFlux, TabulatedFlux
from .profile import solve_profile

__all__ = ["FluxModel", "SimplifiedFlux", "TabulatedFlux", "solve_profile"]
