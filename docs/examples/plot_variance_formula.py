"""
The variance formula and its window
===================================

Linearizing the chain around a stable asymmetric state gives the paper's fluctuation
formula ``std(eps) = [4 N (mu - 4)]^(-1/2)`` for the simplified (constant-temperature)
flux. It is a leading order on both sides (docs/physics.md, 'Fluctuations and the
variance formula'): close to the pitchfork ``mu = 4`` the two wells merge and the
Gaussian picture needs ``mu - 4 >> N^(-1/2)``; away from it the linear-noise variance
departs from its leading order. So at fixed N the formula holds for
``N^(-1/2) << mu - 4 << 1``, a window that opens as N grows.

Here: the exact within-well std of the chain (its stationary law, computed in log space)
divided by the formula, against ``mu - 4`` for N from 100 to 100 000.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced.chain import exact
from reduced.theory.models import SimplifiedFlux

dmu = np.geomspace(1e-3, 3.0, 40)
fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
for N, marker in [(100, "o"), (1000, "s"), (10_000, "^"), (100_000, "v")]:
    ratio = [exact.well_moments(SimplifiedFlux(N=N, mu=4 + d)).std / exact.paper_std(N, 4 + d) for d in dmu]
    ax.semilogx(dmu, ratio, marker=marker, ms=3, label=f"N = {N}")
    ax.axvline(N ** -0.5, color=ax.lines[-1].get_color(), lw=0.8, ls=":")
    best = int(np.argmin(np.abs(np.log(ratio))))
    print(f"N = {N:>6}: exact / formula = {ratio[best]:.4f} at mu - 4 = {dmu[best]:.3g}")
ax.axhline(1.0, color="0.3", lw=0.8)
ax.set(xlabel="mu - 4", ylabel="exact std / [4N(mu-4)]^(-1/2)", ylim=(0, 1.3),
       title="simplified chain; dotted: mu - 4 = N^(-1/2)")
ax.legend(fontsize=8)
plt.show()
