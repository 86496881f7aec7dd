"""The rare-event layer: mean first-passage times far beyond direct simulation.

``splitting``
    The splitting estimator (forward flux sampling, :func:`splitting_mfpt`), with its
    budgets (``budget``).
``direct``
    Brute force, the reference splitting is checked against (:func:`direct_mfpt`).
``dynamics``, ``_trials``
    The contract a dynamics meets (:class:`Dynamics`), the chain and Langevin
    dynamics, and their numba trial kernels.
``weighted_ensemble``
    Weighted-ensemble sampling of an occupation's stationary law and rates, for
    dynamics whose occupation alone is not Markov (the discs).
"""

from .direct import DirectResult, direct_mfpt
from .dynamics import N_LANES, ChainDynamics, Dynamics, LangevinDynamics, Trials
from .splitting import SplittingResult, splitting_mfpt

__all__ = ["splitting_mfpt", "direct_mfpt", "SplittingResult", "DirectResult", "Dynamics", "ChainDynamics",
           "LangevinDynamics", "Trials", "N_LANES"]
