"""sanddemon.particles: the event-driven simulation of the vibrated disc gas.

It imports ``reduced.System`` and nothing else from ``reduced``.
"""

from .profile_case import paper_profile_case
from .simulation import MODES, Simulation

__all__ = ["Simulation", "MODES", "paper_profile_case"]
