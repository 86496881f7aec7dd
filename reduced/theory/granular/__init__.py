"""Granular hydrodynamics of the vibrated columns (theory ``"granular"``, issue 13).

Inelastic smooth hard discs at Navier-Stokes order with Enskog corrections: the equation
of state with Henderson's contact value (:mod:`.eos`), the transport coefficients kappa,
mu and zeta (:mod:`.transport`), one column with the sawtooth floor's exact power and the
vanishing heat flux at the top (:mod:`.column`), and two compartments coupled through the
slit by the discs and the energy they carry (:mod:`.coupled`), whose flux F(N_l, N_r) is a
flux model of the hopping chain (:mod:`.flux`).

>>> from reduced import System
>>> from reduced.theory.granular import solve_granular_profile, solve_pair, GranularFlux
>>> prof = solve_granular_profile(System(), 200.0)        # the paper's Fig. 2 column
>>> pair = solve_pair(System(W=0.8), 143, 37, 0.9)        # F_left, F_right, both profiles
>>> model = GranularFlux(System(W=0.8), 180, 0.9)  # ln F(n, N - n), ~10 s  # doctest: +SKIP

Importing this package registers the theory ``"granular"`` in ``reduced.theory.registry``, so
``solve_profile``, ``slit_flux``, ``flux_table`` (isolated columns), ``HydroFlux`` (the
coupled flux F(N_l, N_r)), ``bifurcation_diagram`` and ``critical_height`` take
``theory="granular"`` (``reduced.theory.registry`` imports it on first use).

Heights are disc-centre heights (the floor acts at z = r). The theory is Navier-Stokes
hydrodynamics: it needs the floor Knudsen number ``1 / (2 sqrt(2) r nbar)`` small; at the
paper's parameters (0.1-0.7) the discs' floor layer and rarefied top leave residuals of
10-30%, which fall in proportion to the Knudsen number (``tests/theory/granular/test_column.py``).
On the discs' own profiles the Navier-Stokes heat law is 1.3-3.6 times off within 0.1 of
the floor (Nbar 150..300), so no boundary condition brings a Navier-Stokes column within
5% there (docs/physics.md, 'Granular hydrodynamics').
"""

import math

import numpy as np

from reduced.theory import registry as theories

from .column import (
    COEFFICIENTS,
    FLOORS,
    TOPS,
    GranularProfile,
    GranularProfileError,
    exobase_mass,
    solve_granular_profile,
)
from .coupled import PairSolution, slit_emission, solve_pair
from .flux import GranularFlux, granular_flux_table, time_flux_table


def _profile(system, nbar_side, *, q_second_term=True):
    return solve_granular_profile(system, nbar_side)  # its floor power is exact: no second term


def _log_emission(system, profile, h):
    """ln of the effusion through the opening |z - h| < S/2 of an isolated column."""
    hh = np.asarray(h, dtype=float)
    out = np.array([math.log(slit_emission(profile, float(x), system.S)[0]) for x in hh.ravel()])
    return out.reshape(hh.shape) if hh.ndim else float(out[0])


def _log_flux_pair(system, nbar_from, nbar_to, h, *, q_second_term=True):
    return solve_pair(system, nbar_from * system.W, nbar_to * system.W, h).log_F_left


def _flux_model(system, N, h, *, cache=True):
    return GranularFlux(system, N, h, cache=cache)


theories.register(theories.Theory(
    "granular", _profile, "granular hydrodynamics of inelastic hard discs coupled through the slit "
    "(Henderson EOS, BDKS/Garzo-Dufty coefficients, exact floor power)", coupled=True,
    log_flux_pair=_log_flux_pair, flux_model=_flux_model, log_emission=_log_emission))

__all__ = ["solve_granular_profile", "GranularProfile", "GranularProfileError", "solve_pair",
           "PairSolution", "slit_emission", "GranularFlux", "granular_flux_table",
           "time_flux_table", "exobase_mass", "COEFFICIENTS", "FLOORS", "TOPS"]
