"""The chain layer: the two-compartment hopping chain on n_left, its diffusion, and their
exact references.

``gillespie``, ``_gillespie``
    Exact SSA and tau-leaping of the birth-death chain (numba).
``langevin``, ``_langevin``
    The Ito SDE for eps: Euler-Maruyama and a weak order 2 scheme (numba), sdeint as
    reference.
``replicas``
    What the two share: checks of a run's length, memory and work, the chunked loop.
``exact``
    Stationary law, moments, mean first-passage times, Fokker-Planck, asymptotics
    (linear noise, WKB, Kramers), autocorrelation times; the exact value of every
    estimator.
"""
