"""sanddemon.particles: the event-driven simulation of the vibrated disc gas.

>>> from reduced import System
>>> from particles import Simulation
>>> sim = Simulation(System(), 360, 0.9, rng=1)       # the paper's Fig. 3 box
>>> sim.run(t=500, progress=False)                     # doctest: +SKIP
>>> sim.eps, sim.profiles(), sim.crossings(), sim.counts, sim.ledger   # doctest: +SKIP

``Simulation`` (``simulation.py``) holds the state and the observables; the numba
kernels live in private modules: ``_events.py`` (exact event times), ``_engine.py``
(event loop, cells, queue, collision rules), ``_state.py`` (allocation, initial state),
``_layout.py`` (names of the array slots). ``paper_profile_case`` reproduces the
paper's Fig. 2 column. The slit convention (a centre changes side exactly when
|z - h| < S/2, so ``S_eff = system.S``) is spelled out in ``simulation.py``.

It imports ``reduced.System`` and nothing else from ``reduced``.
"""

from .profile_case import paper_profile_case
from .simulation import MODES, Simulation

__all__ = ["Simulation", "MODES", "paper_profile_case"]
