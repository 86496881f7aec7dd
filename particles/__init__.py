"""sanddemon.particles: the event-driven simulation of the vibrated disc gas.

It imports ``reduced.System`` and nothing else from ``reduced``.
"""

from .simulation import MODES, Simulation

__all__ = ["Simulation", "MODES"]
