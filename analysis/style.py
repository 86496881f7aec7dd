"""The look of every figure: colours that survive colour-blind readers and greyscale
printing, and sizes readable at a glance.

Colours are the Okabe-Ito palette (Okabe and Ito, "Color Universal Design", 2008), safe
for the common colour-vision deficiencies and ordered so that neighbours differ in
lightness; where a panel carries several curves the writers also give them different
line styles or markers (:data:`LINESTYLES`, :data:`MARKERS`), so that they stay apart in
greyscale. Colour maps are viridis (perceptually uniform, readable in greyscale). Writers
draw inside :func:`styled`, so ``C0, C1, ...`` mean these colours.
"""

from contextlib import contextmanager

import matplotlib
from matplotlib import cycler

# Okabe-Ito, reordered so that neighbours in the cycle differ in lightness too
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#56B4E9", "#CC79A7", "#000000", "#F0E442")
LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 3)), (0, (8, 2)), (0, (3, 1, 1, 1)))
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
CMAP = "viridis"

RC = {
    "axes.prop_cycle": cycler(color=PALETTE),
    "image.cmap": CMAP,
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
    "legend.framealpha": 0.85,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "lines.linewidth": 1.3,
    "lines.markersize": 4,
    "errorbar.capsize": 2,
    "savefig.bbox": "tight",
}


@contextmanager
def styled():
    """Draw figures with the project's style."""
    with matplotlib.rc_context(RC):
        yield


def time_label(units="sim"):
    """Axis label of a time axis: ``"sim"`` for the disc simulation and hydrodynamic
    rates (lengths r, W, h in a unit L, g = m = 1, so time in (L/g)^(1/2)), ``"1/F0"`` for
    the simplified model's reduced time (paper eq. dte), ``"tau"`` for the K-compartment
    flow's reduced time tau = N F0 t (in which the mean-field flow does not depend on N)."""
    return {"sim": "time t  [(L/g)^1/2]", "1/F0": "time t  [1/F0]", "tau": "time tau = N F0 t"}[units]
