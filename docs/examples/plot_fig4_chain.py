"""
The chain: eps(t) and its switches (paper Fig. 4)
=================================================

Reduce the discs to one number, ``n_left``: a disc leaves a compartment holding ``n_side``
discs at the rate ``F(n_side)`` of the slit flux, so ``n_left`` performs a birth-death
chain, ``n -> n - 1`` at ``F(n)`` and ``n -> n + 1`` at ``F(N - n)``
(docs/physics.md, 'The chain'). Above the critical height it is bistable: ``eps`` sits
near ``+eps*`` or ``-eps*``, fluctuates there, and now and then the noise of a finite
number of discs carries it across, as in the paper's Fig. 4.

Here: 180 discs in compartments of width 0.8 (so ``Nbar = 225``, as in the paper), the
rates from the full hydrodynamic theory (``HydroFlux``; time in the disc simulation's
units), simulated exactly by the Gillespie algorithm from the symmetric start. At the
paper's h = 0.9 the gas clusters within a few hundred time units and stays: the chain's
exact mean first-passage time (MFPT) from ``-eps*`` to ``+eps*`` is about 1e12. Closer to
the critical height (h = 0.78) it switches often, and the mean residence time of the run
can be held against the exact MFPT between the hysteresis thresholds the run counts
residences with (``+-eps_in = +-eps*/2``: a residence runs from ``eps >= eps_in`` until
``eps <= -eps_in``, or back; docs/glossary.md, 'Switching').
"""

import matplotlib.pyplot as plt

from reduced import System
from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import stable_asymmetry
from reduced.core.switching import mfpt, residences_of, threshold_counts
from reduced.theory.flux import HydroFlux

fig, axes = plt.subplots(2, 1, figsize=(8, 5.2), layout="constrained")
for ax, h, t_end, dt_sample in [(axes[0], 0.9, 2e3, 1.0), (axes[1], 0.78, 4e5, 20.0)]:
    model = HydroFlux(System(W=0.8), N=180, h=h)  # the flux table is cached on disk
    eps_star = stable_asymmetry(model)
    n_star = round(model.N * (0.5 + eps_star))
    tau = exact.mfpt(model, model.N - n_star, n_star)  # from n_left = N - n* to n*
    run = gillespie.simulate(model, t_end=t_end, dt_sample=dt_sample, n0=90, rng=11, progress=False)
    print(f"h = {h}: eps* = {eps_star:.3f}, exact MFPT from -eps* to +eps* {tau:.3g}; "
          f"{run.events.sum():.3g} jumps in {run.cpu_time:.2f} s CPU")
    res = residences_of(run.switching)
    if res.times().size >= 2:
        n_lo, n_hi = threshold_counts(model.N, run.switching.eps_in)
        est = mfpt(res)
        print(f"    {est.count} completed residences between +-eps_in = +-{run.switching.eps_in:.3f}: mean "
              f"{est.mfpt:.3g} +- {est.stderr:.2g}, exact MFPT {exact.mfpt(model, n_hi, n_lo):.3g}")
    ax.plot(run.t, run.eps[0], lw=0.6, label="exact chain (SSA)")
    for sign in (1, -1):
        ax.axhline(sign * eps_star, color="0.3", ls="--", lw=0.8, label="+-eps* (theory)" if sign > 0 else None)
    ax.set(ylabel="eps = n_left/N - 1/2", ylim=(-0.5, 0.5),
           title=f"h = {h}: exact MFPT from -eps* to +eps* {tau:.2g}")
    ax.legend(loc="lower right", fontsize=8)
axes[1].set_xlabel("time t  [disc simulation units]")
plt.show()
