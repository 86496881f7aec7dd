"""Output of the hopping model: eps(t) of the replicas and the law of |eps| against the
exact stationary law."""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..stages import output


@output("hopping", needs=("hopping",), doc="a short Gillespie run of the hopping model against its exact stationary law")
def _write_hopping(values, out, settings):
    v = values["hopping"]
    eps, t, N = v["eps"], v["t"], v["N"]
    R, S = eps.shape
    out.table(pd.DataFrame({"replica": np.repeat(np.arange(R), S), "t": np.tile(t, R), "eps": eps.ravel()}),
              "hopping_eps.csv")
    hist = pd.DataFrame(v["histogram"])
    out.table(hist, "hopping_histogram.csv")
    fig = Figure(figsize=(8.0, 3.2), layout="constrained")
    a, b = fig.subplots(1, 2)
    for r in range(min(R, 3)):
        a.plot(t, eps[r], lw=0.6)
    a.set_xlabel("t")
    a.set_ylabel("eps")
    b.bar(hist.abs_eps, hist.empirical, width=1.0 / N, alpha=0.5, label="Gillespie")
    b.plot(hist.abs_eps, hist.exact, "k.-", lw=0.8, label="exact stationary law")
    b.set_xlabel("|eps|")
    b.legend(fontsize=8)
    out.figure(fig, "hopping")
    return (f"{R} replicas of N = {N} discs, {int(v['events'].sum())} events in {v['cpu_time']:.2f} s CPU "
            f"(seed {v['seed']}). Time-averaged <|eps|> = {v['mean_abs']:.4f} against the exact "
            f"{v['exact_mean_abs']:.4f}.")
