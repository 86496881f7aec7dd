"""The event-driven disc simulation as the dynamics of a weighted ensemble in n_left
(``reduced.rare.weighted_ensemble``): the stationary distribution of eps and the emission rates at
every occupation, the barrier and the tails included, without holding the discs in a
window.

A walker is a :class:`Simulation` of two compartments without a window; ``advance``
runs it freely for ``tau`` and reads its occupation times and slit crossings (the left
side emits at n_left = N_side, a jump n_left -> n_left - 1; the right side at
N_side = N - n_left, a jump up). A split copies the simulation and kicks the copy's
velocities by a relative ``perturbation`` (rescaled to the same kinetic energy, as in
forward flux sampling, ``particles.dynamics``): the dynamics is deterministic, so an
unperturbed copy would repeat its original, and a kick of 1e-9 grows to O(1) within
about one time unit while changing the physics less than the rounding of a few
collisions.
"""


from reduced.core.validation import instance, nonnegative
from reduced.rare.weighted_ensemble import run_ensemble

from ._settings import generator
from .simulation import Simulation


class DiscWalker:
    """One walker of the ensemble: a free two-compartment run.

    Parameters
    ----------
    simulation : Simulation
        Two compartments, no window; used as it is (not copied).
    perturbation : float
        Relative velocity kick of a split copy (>= 0).
    """

    def __init__(self, simulation, perturbation=1e-9):
        instance("simulation", simulation, Simulation, "a particles.Simulation")
        if simulation.K != 2 or simulation.window != (0, simulation.N):
            raise ValueError("simulation must be a particles.Simulation of two compartments without a window")
        self.sim = simulation
        self.perturbation = nonnegative("perturbation", perturbation)

    @property
    def n(self):
        return self.sim.n_left

    def advance(self, tau):
        """Run for ``tau``; (time at n_left, up-jumps, down-jumps), each of length N + 1."""
        sim = self.sim
        sim.reset_averages()
        sim.run(t=tau, progress=False)
        occ_time, crossed = sim.slit_books()
        return occ_time, crossed[1][::-1].astype(float), crossed[0].astype(float)

    def branch(self, rng):
        twin = self.sim.copy()
        twin.perturb_velocities(rng, self.perturbation)
        return DiscWalker(twin, self.perturbation)


def weighted_ensemble(simulation, *, tau=1.0, iterations=2000, burn=200, bin_width=5, per_bin=4, rng=None,
                      perturbation=1e-9, progress=False):
    """Weighted-ensemble run of the disc gas in bins of n_left.

    Parameters
    ----------
    simulation : Simulation
        A warmed-up two-compartment run without a window, best with ``sample_dt=0``;
        copied, not changed.
    tau : float
        Simulated time between resamplings (> 0; about the time of a few slit
        passages).
    iterations, burn : int
        Iterations in all and those discarded while the weights relax.
    bin_width, per_bin : int
        Occupations per bin and walkers per visited bin.
    rng : int, SeedSequence or Generator, optional
        The resampling and perturbation stream.
    perturbation : float
        Relative velocity kick of a split copy.
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    reduced.rare.weighted_ensemble.EnsembleResult
        Weighted occupation times and jumps at every n_left; ``probability`` is the
        stationary distribution of n_left, ``rates()`` the emission rates
        (``F_down`` at n_left = n is the left side's F(N_side = n), ``F_up`` the right
        side's F(N_side = N - n)).

    Examples
    --------
    >>> from reduced import System
    >>> s = System(W=0.8)
    >>> sim = Simulation(s, 180, 0.9, rng=1, sample_dt=0.0)
    >>> res = weighted_ensemble(sim, iterations=50, burn=10, rng=2)   # doctest: +SKIP
    >>> res.probability, res.rates()                                   # doctest: +SKIP
    """
    DiscWalker(simulation, perturbation)  # validates; the ensemble runs on a copy
    walker = DiscWalker(simulation.copy(), perturbation)
    gen, record = generator(rng)
    return run_ensemble(walker, simulation.N, tau=tau, iterations=iterations, burn=burn, bin_width=bin_width,
                        per_bin=per_bin, rng=gen, seed_record=record, progress=progress)


__all__ = ["weighted_ensemble", "DiscWalker"]
