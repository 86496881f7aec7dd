"""Splitting (forward flux sampling) estimates of the mean first-passage time between
the two asymmetric states, far beyond direct simulation (docs/physics.md, 'Forward flux
sampling'; the method and its rules in ``splitting.estimator``).

- :func:`splitting_mfpt` (``estimator``) and its budgets (``budget``);
- :func:`direct_mfpt` (``direct``), the brute-force reference;
- the dynamics (``dynamics``): the contract :class:`Dynamics` and the adapters
  :class:`ChainDynamics`, :class:`LangevinDynamics`; private kernels in ``_kernels``.
"""

from .direct import DirectResult, direct_mfpt
from .dynamics import N_LANES, ChainDynamics, Dynamics, LangevinDynamics, Trials
from .estimator import SplittingResult, splitting_mfpt

__all__ = ["splitting_mfpt", "direct_mfpt", "SplittingResult", "DirectResult", "Dynamics", "ChainDynamics",
           "LangevinDynamics", "Trials", "N_LANES"]
