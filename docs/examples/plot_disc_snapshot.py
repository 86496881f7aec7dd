"""
The discs themselves: a short run and its snapshot
==================================================

The ground truth behind the theory and the chain is the gas of inelastic hard discs:
``particles.Simulation`` follows every disc exactly, event by event (collisions with
each other, the sawtooth floor, the walls, the slit), with restitution ``e`` and the TC
model against inelastic collapse (docs/physics.md, 'The disc simulation'). Its ``eps``
is sampled as the run goes, and ``analysis.pictures`` draws the discs to scale,
coloured by speed, in their box.

Here: 180 discs at the paper's Fig. 4 state point (compartments of width 0.8, slit at
h = 0.9, so ``Nbar = 225``), started evenly and run for 150 time units: long enough to
see the two sides part, far too short to see a switch.
"""

import matplotlib.pyplot as plt

from analysis.pictures import Box, frame_of, snapshot_figure
from particles import Simulation
from reduced import System

sim = Simulation(System(W=0.8), 180, 0.9, rng=4, sample_dt=1.0)
sim.run(t=150, progress=False)
print(f"t = {sim.t:.0f}: n_left = {sim.n_left} of 180, eps = {sim.n_left / 180 - 0.5:+.3f}")
print(f"{sim.counts['pair']} pair collisions, {sim.counts['slit_crossing']} slit crossings")

eps = sim.eps
fig, ax = plt.subplots(figsize=(6.4, 2.8), layout="constrained")
ax.plot(eps.t, eps.eps)
ax.set(xlabel="time t  [disc simulation units]", ylabel="eps = n_left/N - 1/2", ylim=(-0.5, 0.5),
       title="N = 180, h = 0.9: eps(t) of the discs")

# %%
# The discs at the end of the run, to scale (a disc's radius is 0.01), coloured by
# speed; the divider is drawn where it is solid for a disc centre.
fig = snapshot_figure(frame_of(sim), Box.of(sim), title=f"t = {sim.t:.0f}")
plt.figure(fig)  # a plain matplotlib Figure (fig.savefig writes it); hand it to pyplot to show it
plt.show()
