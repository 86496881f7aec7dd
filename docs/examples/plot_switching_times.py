"""
Mean first-passage times against N
===================================

Below the critical driving the demon holds most discs on one side, but not forever: the
noise of a finite number of discs eventually carries ``eps`` over the saddle at
``eps = 0``, and the gas switches sides. The mean first-passage time (MFPT) from one state
to the other grows exponentially with N, ``ln tau ~ N * barrier`` (docs/physics.md, 'Switching'), which is why a macroscopic
demon never switches.

A switch is counted the way the simulations count it: a residence in the lower state starts
when ``eps`` reaches the hysteresis threshold ``-eps_in`` (a fixed fraction of ``eps*``)
and ends when it reaches ``+eps_in`` (and the other way round). Here: the simplified chain at ``mu = 5``; the
exact mean first-passage time between the two thresholds (a linear recursion solved in
log space), the Kramers asymptotics of the Langevin equation (well to other well), and
direct Gillespie runs for the smallest N, whose mean residence times carry a standard
error.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced.chain import exact, gillespie
from reduced.chain.exact.asymptotics import hysteresis_threshold
from reduced.core.switching import mfpt, residences_of
from reduced.theory.models import SimplifiedFlux

mu = 5.0
Ns = np.arange(20, 401, 20)
tau_exact, tau_kramers = [], []
for N in Ns:
    m = SimplifiedFlux(N=int(N), mu=mu)
    eps_in = hysteresis_threshold(m)
    tau_exact.append(exact.mfpt(m, eps_start=-eps_in, eps_target=eps_in))
    tau_kramers.append(exact.kramers_mfpt(m, target="other_well"))

sim_N, sim_tau, sim_err = [], [], []
for N in (20, 40, 60):
    m = SimplifiedFlux(N=N, mu=mu)
    run = gillespie.simulate(m, t_end=2e5, dt_sample=0.5, n_replicas=2, rng=N, progress=False)
    fp = mfpt(residences_of(run.switching))  # both states pooled
    sim_N.append(N), sim_tau.append(fp.mfpt), sim_err.append(fp.stderr)
    print(f"N = {N}: SSA {fp.mfpt:.4g} +- {fp.stderr:.2g} ({fp.count} residences), "
          f"exact {tau_exact[list(Ns).index(N)]:.4g}")

fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
ax.semilogy(Ns, tau_exact, "-", label="exact chain, -eps_in to +eps_in")
ax.semilogy(Ns, tau_kramers, "--", label="Kramers (Langevin)")
ax.errorbar(sim_N, sim_tau, yerr=sim_err, fmt="o", ms=4, label="Gillespie runs")
ax.set(xlabel="number of discs N", ylabel="MFPT between -eps_in and +eps_in  [1/F0]", title=f"simplified chain, mu = {mu}")
ax.legend(fontsize=8)
plt.show()
