"""particles: the event-driven simulation of the vibrated disc gas.

>>> from reduced import System
>>> from particles import Simulation
>>> sim = Simulation(System(), 360, 0.9, rng=1)       # the paper's Fig. 3 box
>>> sim.run(t=500, progress=False)                     # doctest: +SKIP
>>> sim.eps, sim.profiles(), sim.crossings(), sim.counts, sim.ledger   # doctest: +SKIP
>>> row = Simulation(System(), 540, 0.9, K=3, rng=1)  # three compartments, two slits
>>> row.run(t=500, progress=False)                     # doctest: +SKIP
>>> row.n_k, row.occupations, row.crossings()          # doctest: +SKIP
>>> row.set_h(0.95)                                    # doctest: +SKIP

``Simulation`` (``simulation.py``) holds the state and the observables of two or K
compartments in a row or a ring (or one column), also of runs held in a window of
n_left; ``ParticleDynamics`` (``dynamics.py``) drives it for forward flux sampling,
``DiscWalker`` (``ensemble.py``) for a weighted ensemble, and ``rates.py`` measures the
emission rates F(N_side) of the discs (same-run, windowed, ensemble).
The numba kernels live in private modules: ``_events.py`` (exact event times),
``_engine.py`` (event loop, cells, queue, collision rules and event handlers),
``_state.py`` (the named state the kernels share, its allocation and initial state),
``_layout.py`` (slot names of the small parameter and counter arrays), ``_settings.py``
(validation and defaults of the arguments), ``_tables.py`` (the observables as tables);
``_checkpoint.py`` writes checkpoints and refuses any file that is not a valid one
(:class:`CheckpointError`). ``paper_profile_case`` reproduces the paper's Fig. 2
column. The slit convention (a centre changes compartment exactly when |z - h| < S/2,
so ``S_eff = system.S``) is spelled out in ``simulation.py``.

It stands on ``reduced`` (the parameters and argument checks of ``reduced.core``, the
flux models of ``reduced.theory``, the rare-event machinery of ``reduced.rare``), which
imports nothing of it (docs/architecture.md).
"""

from ._checkpoint import CheckpointError
from .dynamics import ParticleDynamics
from .profile_case import paper_profile_case
from .simulation import MODES, Simulation

__all__ = ["Simulation", "MODES", "CheckpointError", "ParticleDynamics", "paper_profile_case"]
