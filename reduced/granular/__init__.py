"""Granular hydrodynamics of the vibrated columns (theory ``"granular"``, issue 13).

Inelastic smooth hard discs at Navier-Stokes order with Enskog corrections: the equation
of state with Henderson's contact value (:mod:`.eos`), the transport coefficients kappa,
mu and zeta (:mod:`.transport`), one column with the sawtooth floor's exact power and the
vanishing heat flux at the top (:mod:`.column`), and two compartments coupled through the
slit by the discs and the energy they carry (:mod:`.coupled`), whose flux F(N_l, N_r) is a
flux model of the hopping chain (:mod:`.flux`).
"""

from .column import (COEFFICIENTS, FLOORS, TOPS, GranularProfile, GranularProfileError,
                     exobase_mass, solve_granular_profile)
from .coupled import PairSolution, slit_emission, solve_pair
from .flux import GranularFlux, granular_flux_table, time_flux_table

__all__ = ["solve_granular_profile", "GranularProfile", "GranularProfileError", "solve_pair",
           "PairSolution", "slit_emission", "GranularFlux", "granular_flux_table",
           "time_flux_table", "exobase_mass", "COEFFICIENTS", "FLOORS", "TOPS"]
