"""Slow, plainly correct oracles for K compartments (tests only).

Brute-force enumeration of the compositions, a dense generator written from the rule
"a disc crosses slit s from k to j at the rate F_s(N_k) (or F_s(N_k, N_j))", its null
vector and its first-passage times by dense linear algebra, and the mean-field flow
written per compartment (loss through each slit, gain from each neighbour).
"""

from dataclasses import dataclass
import itertools
import math

import numpy as np
import scipy.linalg

from reduced.theory.models import FluxModel


@dataclass(frozen=True)
class CoupledFlux(FluxModel):
    """A receiver-dependent toy flux in reduced units: the simplified flux of the
    emitter times a factor that no product of one-compartment terms can absorb,
    ``log F(n_from, n_to) = 2 log n_from - mu x_from^2 + alpha x_from x_to`` (x = n/N).
    For two compartments ``log_rate(n) = log_rate_pair(n, N - n)``."""

    N: int
    mu: float
    alpha: float

    def log_rate_pair(self, n_from, n_to):
        n_from = np.asarray(n_from, dtype=float)
        x, y = n_from / self.N, np.asarray(n_to, dtype=float) / self.N
        with np.errstate(divide="ignore"):
            return 2.0 * np.log(n_from) - self.mu * x * x + self.alpha * x * y

    def _log_rate(self, n):
        return self.log_rate_pair(n, self.N - n)


def slits(K, ring):
    return [(k, (k + 1) % K) for k in range(K if ring else K - 1)]


def compositions(N, K):
    return [c for c in itertools.product(range(N + 1), repeat=K) if sum(c) == N]


def _log_rate(model, n_from, n_to):
    if hasattr(model, "log_rate_pair"):
        return float(model.log_rate_pair(np.array([float(n_from)]), np.array([float(n_to)]))[0])
    return float(model.log_rate(np.array([float(n_from)]))[0])


def product_law(model, K):
    """(compositions, probabilities) of pi ~ prod_k w(N_k), w(n) = prod 1/F(m)."""
    N = model.N
    lF = [_log_rate(model, m, 0) if m else 0.0 for m in range(N + 1)]
    lw = np.concatenate([[0.0], -np.cumsum(lF[1:])])
    comps = compositions(N, K)
    lp = np.array([sum(lw[list(c)]) for c in comps])
    lZ = float(np.logaddexp.reduce(lp))
    return comps, np.exp(lp - lZ), lZ


def dense_generator(models, K, ring, N):
    """(compositions, Q) with Q[a, b] the rate a -> b; models: one per slit."""
    comps = compositions(N, K)
    index = {c: i for i, c in enumerate(comps)}
    Q = np.zeros((len(comps), len(comps)))
    for i, c in enumerate(comps):
        for s, (a, b) in enumerate(slits(K, ring)):
            for k, j in ((a, b), (b, a)):
                if c[k] == 0:
                    continue
                d = list(c)
                d[k] -= 1
                d[j] += 1
                Q[i, index[tuple(d)]] += math.exp(_log_rate(models[s], c[k], c[j]))
        Q[i, i] = -Q[i].sum()
    return comps, Q


def null_vector(Q):
    """The stationary law of a dense generator: the left null vector, normalised."""
    v = scipy.linalg.null_space(Q.T)[:, 0]
    return v / v.sum()


def dense_mfpt(Q, start, target):
    """Mean first-passage times from index ``start`` into the index set ``target``."""
    T = [i for i in range(Q.shape[0]) if i not in set(target)]
    tau = np.linalg.solve(Q[np.ix_(T, T)], -np.ones(len(T)))
    return float(tau[T.index(start)])


def flow(models, K, ring, n):
    """dN_k/dt per compartment: sum over k's slits of [gain F(N_j) - loss F(N_k)]."""
    out = np.zeros(K)
    for k in range(K):
        for s, (a, b) in enumerate(slits(K, ring)):
            if k in (a, b):
                j = b if k == a else a
                out[k] += math.exp(_log_rate(models[s], n[j], n[k])) - math.exp(_log_rate(models[s], n[k], n[j]))
    return out
