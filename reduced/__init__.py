"""sanddemon.reduced: the hydrodynamic theory (profiles, slit flux, bifurcation) and the
reduced stochastic models of the granular Maxwell's demon (Eggers, PRL 83, 5322, 1999)."""

from .system import System

__all__ = ["System"]
