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
the full and the simplified theory, and each theory's critical height. The simplified
theory's roots are exact and cheap, so its branch is drawn on a dense grid; the full
theory solves profiles, on a coarser grid refined just above its pitchfork. The
symmetric state ``eps = 0`` is a state of both theories and is drawn once: stable in
both below the simplified critical height, in the full theory alone up to its own.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height

s = System()
nbar = 225
h_max = 1.4
h_c = {theory: critical_height(s, nbar, theory=theory) for theory in ("full", "simplified")}
grids = {  # eps* rises like sqrt(h - h_c): heights crowd on the pitchfork
    "full": np.unique(np.r_[np.linspace(0.3, h_max, 23), h_c["full"] + np.geomspace(1e-4, 0.08, 8)]),
    "simplified": h_c["simplified"] + np.r_[0.0, np.geomspace(1e-6, h_max - h_c["simplified"], 300)],
}

fig, ax = plt.subplots(figsize=(6, 3.8), layout="constrained")
for theory, colour in [("full", "C0"), ("simplified", "C1")]:
    df = bifurcation_diagram(s, nbar, grids[theory], theory=theory)
    print(f"{theory:>10}: critical height h_c = {h_c[theory]:.4f}")
    asym = df[(df.branch == "asymmetric") & df.stable]  # here every asymmetric state is stable
    for sign in (1, -1):
        part = asym[np.sign(asym.eps) == sign].sort_values("h")
        ax.plot(np.r_[h_c[theory], part.h], np.r_[0.0, part.eps], "-", color=colour,
                label=f"{theory}: eps* != 0 (stable)" if sign == 1 else None)
    ax.axvline(h_c[theory], color=colour, lw=0.8, alpha=0.6)
lo, hi = sorted(h_c.values())
ax.plot([0.3, lo], [0, 0], "-", color="k", label="eps = 0: stable in both")
ax.plot([lo, hi], [0, 0], "-.", color="C0", label="eps = 0: stable in the full theory only")
ax.plot([hi, h_max], [0, 0], ":", color="k", label="eps = 0: unstable in both")
ax.set(xlabel="slit height h", ylabel="asymmetry eps = n_left/N - 1/2",
       title="stationary states, Nbar = 225")
ax.legend(loc="upper left", fontsize=7)
plt.show()
