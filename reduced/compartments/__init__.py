"""K compartments: the granular Maxwell's demon with more than two boxes.

Eggers' demon (PRL 83, 5322 (1999)) has two compartments joined by a slit; the flux
through it, F(n) of the emitting side (paper eq. (stat); eq. (dte) with the constant
temperature profile), rises with n for a dilute gas and falls once the gas is so dense
that it cools and sinks below the slit. Van der Meer, van der Weele and Lohse (PRE 63,
061304 (2001)) put K compartments in a row: each compartment loses F(N_k) through each
of its slits. Beyond K = 2 the clustering transition is no longer a pitchfork: the
one-peaked (clustered) states appear at a saddle-node, below the point mu = K^2 where
the uniform state loses stability, so the two coexist and the transition is hysteretic,
more so as K grows.

Modules
-------
``geometry``
    :class:`Geometry` (K, row or ring, slit heights) and :class:`Compartments` (a
    geometry and the flux model of each slit; ``case`` "product" or "generator").
``meanfield``
    The flow ``dN_k/dt = sum_s [F(N_j) - F(N_k)]``, its Jacobian and eigenvalues on
    sum dN = 0.
``branches``
    The stationary states (uniform, one-peaked, multi-peaked, every arrangement) of one
    shared flux, and the diagrams against mu (simplified flux in reduced units) and
    against h (any flux route), every saddle-node located by a root solve;
    :func:`saddle_node_mu`.
``law``
    The exact stationary law of the hopping chain: product form (a zero-range process)
    by log-space convolution, or the generator's null vector on the lattice
    (:func:`lattice_law`); :func:`cluster_fraction_distribution`, the law of
    max_k N_k / N.
``collapse``
    The life time of a cluster past its saddle-node: the bottleneck law's normal form
    (:func:`bottleneck`) and the mean-field life time of any flux route
    (:func:`cluster_lifetime`).
``lattice``
    The chain on the composition lattice: sparse generator, the law when the product
    form fails (receiver-dependent or differently shaped slit fluxes), exact mean
    first-passage times (GTH elimination; :class:`LatticePassage`).
``gillespie``
    The hopping chain on the compositions: exact SSA and tau-leaping
    (:func:`simulate_chain`, ``gillespie.simulate``; :class:`ChainResult`), continued runs
    (:class:`ChainState`) and schedules of slit heights (:func:`ramp`).
``langevin``
    The Langevin equation in K - 1 dimensions, one Ito noise per slit, Euler-Maruyama
    with reflection at N_k = 0 (:func:`simulate_langevin`, ``langevin.simulate``;
    :class:`LangevinResult`).
``dynamics``
    Forward flux sampling of the cluster's hop from one end of a row to the other:
    :class:`CompartmentDynamics` for ``reduced.rare.splitting_mfpt``, its order
    parameter :func:`order` (the centre of mass) and :func:`cluster_start`.

(``simulate_chain`` and ``simulate_langevin`` are the modules' ``simulate``, renamed
here so that the package's names do not hide its modules.)
"""

from .branches import Bifurcation, bifurcation_h, bifurcation_mu, saddle_node_mu, stationary_states, table_log_flux
from .collapse import Bottleneck, bottleneck, cluster_lifetime, reduced_lifetime
from .dynamics import CompartmentDynamics, cluster_start, order
from .geometry import CASES, Compartments, Geometry, compartments
from .gillespie import ChainResult, ChainRun, ChainState, Ramp, default_start, ramp, simulate as simulate_chain  # noqa: F401
from .langevin import LangevinResult, LangevinRun, simulate as simulate_langevin  # noqa: F401
from .lattice import FirstPassage, CompositionLattice, LatticePassage, cluster_passage, generator, mfpt  # noqa: F401 (FirstPassage: former name)
from .law import (
                  ClusterLaw,
                  StationaryLaw,
                  cluster_fraction_distribution,
                  cluster_law,
                  lattice_law,
                  stationary_law,
                  time_stationary_law,
)
from .meanfield import eigenvalues, flow, jacobian

__all__ = ["Geometry", "Compartments", "compartments", "CASES",
           "flow", "jacobian", "eigenvalues", "stationary_states",
           "Bifurcation", "bifurcation_mu", "bifurcation_h", "saddle_node_mu", "table_log_flux",
           "StationaryLaw", "stationary_law", "ClusterLaw", "cluster_law", "cluster_fraction_distribution",
           "time_stationary_law",
           "Bottleneck", "bottleneck", "cluster_lifetime", "reduced_lifetime",
           "CompositionLattice", "generator", "lattice_law", "LatticePassage", "mfpt", "cluster_passage",
           "ChainResult", "ChainState", "Ramp", "simulate_chain", "ramp", "default_start",
           "LangevinResult", "simulate_langevin",
           "CompartmentDynamics", "order", "cluster_start"]
