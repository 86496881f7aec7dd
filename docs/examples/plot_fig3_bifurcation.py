"""
The bifurcation: asymmetry against slit height (paper Fig. 3)
=============================================================

Two compartments exchange discs through a slit at height h. In the steady state the
fluxes balance, ``F(Nbar_l) = F(Nbar_r)`` (paper eq. (stat)). The symmetric state always
balances; it is stable while the flux out of a compartment grows with its load. A high
slit sees mainly the dilute upper part of the column, where a crowded compartment is
colder and its gas lies lower: above a critical height the flux *falls* with the load,
the symmetric state loses stability in a pitchfork, and two asymmetric states
``eps = n_left/N - 1/2 = +-eps*`` take over. In the simplified theory the control
parameter is ``mu`` of eq. (mu), and the pitchfork is at ``mu = 4`` exactly.

Here: the stationary states against h for ``Nbar = N/W = 225`` (the paper's Fig. 3), in
the full and the simplified theory, and each theory's critical height.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height

s = System()
nbar = 225

fig, ax = plt.subplots(figsize=(6, 3.8), layout="constrained")
for theory, colour in [("full", "C0"), ("simplified", "C1")]:
    h_c = critical_height(s, nbar, theory=theory)
    # a coarse grid, refined just above the pitchfork where eps* rises like sqrt(h - h_c)
    hs = np.unique(np.r_[np.linspace(0.3, 1.4, 23), h_c + np.geomspace(1e-4, 0.08, 8)])
    df = bifurcation_diagram(s, nbar, hs, theory=theory)
    print(f"{theory:>10}: critical height h_c = {h_c:.4f}")
    for stable, style in [(True, "-"), (False, ":")]:
        for branch in ("symmetric", "asymmetric"):
            for sign in (1, -1):
                part = df[(df.stable == stable) & (df.branch == branch) & (np.sign(df.eps) * sign >= 0)]
                part = part.sort_values("h")
                label = f"{theory}, {'stable' if stable else 'unstable'}" if branch == "asymmetric" and sign == 1 else None
                ax.plot(part.h, part.eps, style, color=colour, label=label)
    ax.axvline(h_c, color=colour, lw=0.8, alpha=0.6)
ax.set(xlabel="slit height h", ylabel="asymmetry eps = n_left/N - 1/2",
       title="stationary states, Nbar = 225")
ax.legend(loc="upper left", fontsize=8)
plt.show()
