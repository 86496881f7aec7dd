"""The bottom layer: what every other layer of ``reduced`` and ``particles`` stands on.

``system``
    :class:`System`, the parameters of the box, and the eps/count conversions.
``validation``
    The argument checks of every public entry point, and the memory and work limits.
``seeding``, ``_rng``
    Independent random streams per replica (``SeedSequence.spawn``) and the numba
    generator (xoshiro256**) the kernels draw from.
``recording``, ``_recording``
    What a long run keeps: every sample, or a histogram with block sums.
``switching``, ``_switching``
    Switching entries (hysteresis), residences and the mean first-passage times read off
    them.
``estimators``
    Batch means, integrated autocorrelation times, the delete-one jackknife.
``msm``
    Lag-time Markov models of integer trajectories: transition counts, the reversible
    maximum-likelihood matrix, implied timescales, the Chapman-Kolmogorov test, MFPTs,
    core sets.
``cache``
    A content-addressed disk cache of arrays.
``compat``
    The old module paths of the flat layout.
"""

from .system import System, count_at_least, count_at_most, eps_of_count, nearest_count

__all__ = ["System", "eps_of_count", "nearest_count", "count_at_least", "count_at_most"]
