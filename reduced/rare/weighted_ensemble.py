"""Weighted-ensemble sampling of an occupation's stationary distribution, for dynamics
whose occupation alone is not Markov.

A hopping chain needs a rate F(n) at every occupation, the barrier between the two
states included, which a free run rarely visits. Holding a run in a window of n
measures the rate of a compartment that has *adapted* to a long stay there; a free run
only passes through such occupations on brief excursions, before the compartments
relax (docs/physics.md, 'Predictive rates'). The weighted ensemble (Huber and Kim,
Biophys. J. 70, 97 (1996); Zhang, Jasnow and Zuckerman, J. Chem. Phys. 132, 054107
(2010)) reaches every bin of n without changing the dynamics: walkers carry weights
that sum to one, run freely for a time ``tau``, and are then resampled in each bin of n
to ``per_bin`` walkers, splitting the heaviest (two copies of half its weight, the
copy's state slightly perturbed) and merging the two lightest (one survives, with
probability proportional to its weight, and takes both weights). Resampling conserves
the weight in every bin and is unbiased, so the weighted occupation times estimate the
stationary distribution of the full dynamics, memory included, and a walker deep in a
tail got there on an excursion of the free dynamics, as in a free run.

The walker contract (duck-typed, like ``reduced.rare``'s dynamics):
``walker.n`` (the occupation now, an int in 0..N), ``walker.advance(tau)`` (run for
``tau``; returns three float arrays of length N + 1 indexed by the occupation: time
spent there, up-jumps and down-jumps from there) and ``walker.branch(rng)`` (an
independent copy, perturbed so that it does not repeat the original's future).
``particles.ensemble`` adapts the disc simulation.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from reduced.core.validation import check_work, integer, positive

_TINY = 1e-300  # weights below this would underflow a product; resampling keeps them above


@dataclass(frozen=True)
class EnsembleResult:
    """Weighted occupation statistics after the burn-in.

    Attributes
    ----------
    blocks : ndarray, shape (n_blocks, 3, N + 1)
        ``time``, ``up`` and ``down`` of consecutive blocks of iterations (for
        batch-means errors).
    iterations, burn, tau, per_bin, bin_width : run parameters
    walkers : float
        Mean number of walkers per iteration.
    splits, merges : int
        Resampling counters.
    seed : dict
        How the resampling stream was seeded.
    success : bool
        Every weight stayed finite and positive and the weights summed to one.
    message : str
    """

    blocks: np.ndarray
    iterations: int
    burn: int
    tau: float
    per_bin: int
    bin_width: int
    walkers: float
    splits: int
    merges: int
    seed: dict
    success: bool
    message: str

    @property
    def time(self):
        """Weighted time at each occupation, shape (N + 1,) (weights sum to one, so
        ``time.sum()`` is the number of measured iterations times ``tau``)."""
        return self.blocks[:, 0].sum(axis=0)

    @property
    def up(self):
        """Weighted jumps n -> n + 1 from each occupation, shape (N + 1,)."""
        return self.blocks[:, 1].sum(axis=0)

    @property
    def down(self):
        """Weighted jumps n -> n - 1 from each occupation, shape (N + 1,)."""
        return self.blocks[:, 2].sum(axis=0)

    @property
    def probability(self):
        """The stationary distribution of the occupation, shape (N + 1,)."""
        return self.time / self.time.sum()

    def rates(self):
        """Jump rates out of every visited occupation: columns n, time, up, down,
        F_up = up / time, F_down = down / time."""
        time, up, down = self.blocks.sum(axis=0)
        keep = time > 0
        t = time[keep]
        return pd.DataFrame({"n": np.arange(time.size)[keep], "time": t, "up": up[keep], "down": down[keep],
                             "F_up": up[keep] / t, "F_down": down[keep] / t})


def _resample(walkers, weights, bin_width, per_bin, rng):
    """Split and merge within each bin of the occupation to ``per_bin`` walkers; the
    weight of every bin is conserved. Returns (walkers, weights, splits, merges)."""
    bins = {}
    for w, x in zip(walkers, weights):
        bins.setdefault(w.n // bin_width, []).append([x, w])
    out_w, out_x, splits, merges = [], [], 0, 0
    for b in sorted(bins):
        group = bins[b]
        while len(group) > per_bin:
            group.sort(key=lambda e: e[0])
            (xa, a), (xb, b_) = group[0], group[1]
            keep = a if rng.random() * (xa + xb) < xa else b_
            group = [[xa + xb, keep]] + group[2:]
            merges += 1
        while len(group) < per_bin:
            group.sort(key=lambda e: -e[0])
            x, w = group[0]
            if x < 2 * _TINY:
                break
            group = [[0.5 * x, w], [0.5 * x, w.branch(rng)]] + group[1:]
            splits += 1
        for x, w in group:
            out_x.append(x)
            out_w.append(w)
    return out_w, np.array(out_x), splits, merges


def run_ensemble(walker, N, *, tau, iterations, burn, bin_width, per_bin, rng, seed_record=None,
                 n_blocks=10, progress=False):
    """Weighted-ensemble run from one walker (the algorithm; ``weighted_ensemble`` in
    ``particles.ensemble`` validates the disc case).

    Parameters
    ----------
    walker : object
        The first walker (weight 1); see the module docstring for the contract.
    N : int
        Largest occupation (the arrays have N + 1 entries).
    tau : float
        Time between resamplings (> 0).
    iterations, burn : int
        Iterations in all and those discarded at the start (0 <= burn < iterations).
    bin_width, per_bin : int
        Occupations per bin and walkers kept in every visited bin (>= 1).
    rng : numpy.random.Generator
        The resampling stream (also handed to ``branch``).
    seed_record : dict, optional
        How ``rng`` was seeded, stored in the result.
    n_blocks : int
        Blocks of the measured iterations kept for batch-means errors.

    Returns
    -------
    EnsembleResult
    """
    N = integer("N", N, lo=1)
    tau = positive("tau", tau)
    iterations = integer("iterations", iterations, lo=1)
    burn = integer("burn", burn, lo=0, hi=iterations - 1)
    bin_width = integer("bin_width", bin_width, lo=1, hi=N + 1)
    per_bin = integer("per_bin", per_bin, lo=1)
    n_blocks = integer("n_blocks", n_blocks, lo=1, hi=iterations - burn)
    check_work(float(iterations) * per_bin * (N // bin_width + 1), "iterations x walkers of the ensemble")
    walkers, weights = [walker], np.ones(1)
    size = N + 1
    blocks = np.zeros((n_blocks, 3, size))
    edges = np.linspace(burn, iterations, n_blocks + 1).astype(int)
    splits = merges = 0
    count = 0.0
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=iterations, unit="it")
    ok, message = True, "the ensemble ran to the end"
    try:
        for it in range(iterations):
            measured = it >= burn
            k = int(np.searchsorted(edges, it, side="right")) - 1 if measured else -1
            for w, x in zip(walkers, weights):
                t_n, u_n, d_n = w.advance(tau)
                if measured:
                    blk = blocks[min(k, n_blocks - 1)]
                    blk[0] += x * t_n
                    blk[1] += x * u_n
                    blk[2] += x * d_n
            walkers, weights, s_, m_ = _resample(walkers, weights, bin_width, per_bin, rng)
            splits += s_
            merges += m_
            count += len(walkers)
            total = weights.sum()
            if not (np.all(np.isfinite(weights)) and np.all(weights > 0) and abs(total - 1.0) < 1e-9):
                ok, message = False, f"the weights left the simplex at iteration {it} (sum {total!r})"
                break
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if ok and not np.all(np.isfinite(blocks)):
        ok, message = False, "a walker returned a non-finite time or jump count"
    return EnsembleResult(blocks=blocks, iterations=iterations, burn=burn,
                          tau=tau, per_bin=per_bin, bin_width=bin_width, walkers=count / max(iterations, 1),
                          splits=splits, merges=merges, seed=seed_record or {}, success=ok, message=message)
