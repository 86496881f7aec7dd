"""
The column: density and temperature profiles (paper Fig. 2)
===========================================================

One compartment of the demon is a column of inelastic discs above a vibrating floor. The
floor injects energy, the collisions dissipate it, and gravity holds the gas down; the
hydrodynamic balance of mass, momentum and energy (paper eqs. (equ), (Q), (bound)) gives
the density n(z) and the granular temperature T(z). The temperature falls with height:
the energy comes from below and is lost on the way up. The paper's simplified theory
keeps T constant at the value where the floor's input balances the losses (eq. (const)),
which makes the density a barometric exponential.

Here: the profiles of the paper's Fig. 2 column (320 discs in a column of width 1.6,
i.e. ``nbar = 200`` discs per unit width), in the full theory and the simplified one.
"""

import matplotlib.pyplot as plt
import numpy as np

from reduced import System
from reduced.theory.profile import constant_temperature_profile, solve_profile

s = System()  # r = 0.01, e = 0.95, v_b = 0.149, g = 1, W = 1.6, S = 0.1
full = solve_profile(s, nbar=200)
simple = constant_temperature_profile(s, 200)
print(f"full theory: T(0) = {full.T0:.5f}, T at the top = {full.T_top:.5f}")
print(f"mass and energy balance residuals: {full.mass_residual:.1e}, {full.energy_residual:.1e}")
print(f"simplified theory: T = {simple.T0:.5f}")

z = np.linspace(0.0, 1.5, 300)
fig, (ax_n, ax_T) = plt.subplots(1, 2, figsize=(8, 3.4), layout="constrained")
ax_n.plot(z, full.n(z), label="full theory")
ax_n.plot(z, simple.n(z), "--", label="simplified (constant T)")
ax_n.set(xlabel="height z", ylabel="discs per unit area n(z)", title="density")
ax_n.legend()
ax_T.plot(z, full.T(z), label="full theory")
ax_T.plot(z, simple.T(z), "--", label="simplified (constant T)")
ax_T.set(xlabel="height z", ylabel="granular temperature T(z)", title="temperature")
ax_T.legend()
plt.show()
