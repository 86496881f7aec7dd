"""The observables of a :class:`particles.Simulation` as tables (pandas, no engine code):
the occupations at the sampling times, the time-averaged profiles per compartment, the
occupation times and the measured slit fluxes, built from the engine's state.

Two compartments keep the tables they always had (sides "left" and "right", eps); K >= 3
compartments and the ring have tables indexed by compartment k and slit d (divider d
joins compartments d and d + 1 mod K; its "left" side is compartment d).
"""

import numpy as np
import pandas as pd

from . import _layout as L

CROSSING_COLUMNS = ["side", "N_side", "Nbar_side", "crossings", "reflections", "attempts",
                    "time", "F", "F_err"]


def occupations(samples, K):
    """DataFrame t, N_0 .. N_{K-1} of the recorded samples ((1 + K, n) array)."""
    out = {"t": samples[0]}
    for k in range(K):
        out[f"N_{k}"] = samples[1 + k].astype(np.int64)
    return pd.DataFrame(out)


def eps(samples, N):
    """DataFrame t, n_left, eps = n_left / N - 1/2 of two compartments' samples."""
    return pd.DataFrame({"t": samples[0], "n_left": samples[1].astype(np.int64),
                         "eps": samples[1] / N - 0.5})


def occupation_time(s):
    """DataFrame compartment, N_k, time: the time each compartment spent holding N_k
    discs (rows with time > 0)."""
    K, n1 = s.occ_time.shape
    df = pd.DataFrame({"compartment": np.repeat(np.arange(K), n1),
                       "N_k": np.tile(np.arange(n1), K), "time": s.occ_time.ravel()})
    return df[df.time > 0].reset_index(drop=True)


def profiles(s, W, names):
    """Time-averaged profiles per compartment: rows of each compartment, labelled by
    ``names`` in a column ``side`` (two compartments, the column) or, if ``names`` is
    None, by their index in a column ``compartment``."""
    ns = int(s.ist[L.PROF_SAMPLES])
    dz = s.prm[L.DZP]
    K, nb, _ = s.prof.shape
    cnt, sx, sz = (s.prof[:, :, c].ravel() for c in range(3))
    with np.errstate(invalid="ignore", divide="ignore"):
        tx, tz = sx / cnt, sz / cnt
    k = np.repeat(np.arange(K), nb)
    label = {"side": np.asarray(names)[k]} if names is not None else {"compartment": k}
    return pd.DataFrame({**label, "z": np.tile((np.arange(nb) + 0.5) * dz, K),
                         "n": cnt / (max(ns, 1) * W * dz), "T": 0.5 * (tx + tz), "Tx": tx,
                         "Tz": tz, "samples": cnt})


def _rates(df, W):
    df = df[df.time > 0].reset_index(drop=True)
    df["attempts"] = df.crossings + df.reflections
    df["Nbar_side"] = df.N_side / W
    df["F"] = df.attempts / df.time
    df["F_err"] = np.sqrt(df.attempts) / df.time
    return df


def crossings_two(s, W):
    """The slit flux of two compartments (or, empty, of the column): rows for side
    "left", "right" and "both" (see ``Simulation.crossings``)."""
    N = s.x.shape[0]
    n = np.arange(N + 1)
    if s.crossed.shape[0] == 0:
        out = ref = np.zeros((2, N + 1), np.int64)
        occ = np.zeros((2, N + 1))
    else:
        out, ref, occ = s.crossed[0], s.reflected[0], s.occ_time
    left = pd.DataFrame({"side": "left", "N_side": n, "crossings": out[0],
                         "reflections": ref[0], "time": occ[0]})
    right = pd.DataFrame({"side": "right", "N_side": n, "crossings": out[1],
                          "reflections": ref[1], "time": occ[1]})
    both = pd.DataFrame({"side": "both", "N_side": n,
                         "crossings": left.crossings.values + right.crossings.values,
                         "reflections": left.reflections.values + right.reflections.values,
                         "time": left.time.values + right.time.values})
    df = _rates(pd.concat([left, right, both], ignore_index=True), W)
    return df[CROSSING_COLUMNS]


def _emitters(s):
    """The emitting compartment of every (divider, way): (D, 2) ints."""
    K = s.occupation.shape[0]
    d = np.arange(s.crossed.shape[0])
    return np.stack([d, (d + 1) % K], axis=1)


def crossings_k(s, W):
    """The slit flux per slit, side and emitter occupation of K >= 3 compartments, and
    the rows of all slits pooled (slit -1, side "both")."""
    D, _, n1 = s.crossed.shape
    emit = _emitters(s)
    df = pd.DataFrame({"slit": np.repeat(np.arange(D), 2 * n1),
                       "side": np.tile(np.repeat(np.array(["left", "right"]), n1), D),
                       "compartment": np.repeat(emit.ravel(), n1),
                       "N_side": np.tile(np.arange(n1), 2 * D),
                       "crossings": s.crossed.ravel(), "reflections": s.reflected.ravel(),
                       "time": s.occ_time[emit.ravel()].ravel()})
    pooled = df.groupby("N_side", as_index=False)[["crossings", "reflections", "time"]].sum()
    pooled.insert(0, "slit", -1)
    pooled.insert(1, "side", "both")
    pooled.insert(2, "compartment", -1)
    df = _rates(pd.concat([df, pooled[df.columns]], ignore_index=True), W)
    return df[["slit", "compartment"] + CROSSING_COLUMNS]


def crossings_pair(s, W):
    """The slit flux per slit, side and the occupations of both compartments of that
    slit (the pair-resolved tables of K >= 3)."""
    parts = []
    emit = _emitters(s)
    for d in range(s.pair_time.shape[0]):
        a, b = np.nonzero(s.pair_time[d] > 0)
        time = s.pair_time[d][a, b]
        for way, name in enumerate(("left", "right")):
            k = emit[d, way]
            mine, theirs = (a, b) if way == 0 else (b, a)
            parts.append(pd.DataFrame({"slit": d, "side": name, "compartment": k,
                                       "N_side": mine, "N_other": theirs,
                                       "crossings": s.pair_crossed[d, way][a, b],
                                       "reflections": 0, "time": time}))
    df = _rates(pd.concat(parts, ignore_index=True), W)
    return df[["slit", "compartment", "side", "N_side", "N_other", "Nbar_side", "crossings",
               "attempts", "time", "F", "F_err"]]
