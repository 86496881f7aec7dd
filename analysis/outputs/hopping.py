"""Output of the hopping model: eps(t) of a replica (the whole run, and a short stretch
where single hops show) and the law of |eps| against the exact stationary law."""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..stages import output
from ..style import time_label


@output("hopping", needs=("hopping",), doc="a short Gillespie run of the hopping model against its exact stationary law")
def _write_hopping(values, out, settings):
    v = values["hopping"]
    eps, t, N = v["eps"], v["t"], v["N"]
    R, S = eps.shape
    out.table(pd.DataFrame({"replica": np.repeat(np.arange(R), S), "t": np.tile(t, R), "eps": eps.ravel()}),
              "hopping_eps.csv")
    hist = pd.DataFrame(v["histogram"])
    out.table(hist, "hopping_histogram.csv")
    fig = Figure(figsize=(10.0, 3.0), layout="constrained")
    a, z, b = fig.subplots(1, 3, width_ratios=[2.2, 1.2, 1.2])
    a.plot(t, eps[0], lw=0.5, color="C0")
    a.set_title(f"replica 1 of {R}: the whole run")
    short = slice(0, max(20, S // 50))
    z.plot(t[short], eps[0, short], ".-", ms=2, lw=0.6, color="C0")
    z.set_title(f"its first {t[short][-1] - t[0]:.3g} time units")
    for ax in (a, z):
        if v["eps_star"] is not None:
            for sign in (1, -1):
                ax.axhline(sign * v["eps_star"], color="C1", lw=0.8, ls="--",
                           label="stable states +-eps*" if (sign == 1 and ax is a) else None)
        ax.set_xlabel(time_label(v["time_units"]))
        ax.set_ylim(-0.52, 0.52)
    a.set_ylabel("eps = n_left/N - 1/2")
    if v["eps_star"] is not None:
        a.legend(loc="lower right")
    b.bar(hist.abs_eps, hist.empirical, width=1.0 / N, color="C4", label="Gillespie (all replicas)")
    b.plot(hist.abs_eps, hist.exact, "k.-", lw=0.8, ms=3, label="exact stationary law")
    b.set_xlabel("|eps|")
    b.set_ylabel("probability")
    b.set_title("law of |eps|")
    b.legend(loc="best")
    out.figure(fig, "hopping")
    return (f"{R} replicas of N = {N} discs, {int(v['events'].sum())} events in {v['cpu_time']:.2f} s CPU "
            f"(seed {v['seed']}). Time-averaged <|eps|> = {v['mean_abs']:.4f} against the exact "
            f"{v['exact_mean_abs']:.4f}.")
