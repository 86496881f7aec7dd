"""The Fokker-Planck quadrature engine: the potential Phi(eps) = int_0^eps 2a/b^2 of the
chain's Ito diffusion and log-space composite Gauss-Legendre quadrature of its
stationary normalization and its mean first-passage double integral
(docs/physics.md, 'The Langevin equation').
"""

import math

import numpy as np
from scipy.special import logsumexp

from ._common import check_model, log_noise_squared, log_ratio

# Gauss-Legendre rule on [-1, 1] and its spectral integration matrix:
# S[j, i] = integral from -1 to t_j of the i-th Lagrange polynomial on the nodes.
_Q = 16
_GL_T, _GL_W = np.polynomial.legendre.leggauss(_Q)


def _spectral_integration_matrix():
    from numpy.polynomial import legendre as L
    coef = np.linalg.inv(L.legvander(_GL_T, _Q - 1))  # column i: Legendre coeffs of l_i
    S = np.empty((_Q, _Q))
    for i in range(_Q):
        S[:, i] = L.legval(_GL_T, L.legint(coef[:, i], lbnd=-1))
    return S


_GL_S = _spectral_integration_matrix()

# Base panels for the potential: Chebyshev-clustered towards the walls, where at large
# mu the drift changes on a scale ~exp(-mu/2); eps = 0 is an edge.
_P0 = 256
# A panel is cut so that Phi changes by at most this across a part (exp(Phi) by e^4: the
# 16-point rule and the spectral integration are then accurate to ~1e-13)
_MAX_DPHI = 4.0
_MAX_PANELS = 400_000  # beyond this N times the barrier is too large for the quadrature
_BASE_EDGES = -0.5 * np.cos(np.pi * np.arange(_P0 + 1) / _P0)
_BASE_EDGES[_P0 // 2] = 0.0


class Diffusion:
    """The Fokker-Planck problem of one model: potential Phi(eps) = int_0^eps 2a/b^2
    (so that p ~ exp(Phi)/b^2) and log-space composite Gauss-Legendre quadrature."""

    def __init__(self, model):
        self.model = model
        self.N = check_model(model)
        e = _BASE_EDGES
        nodes, w = self._nodes(e)
        panel = (w * self.dphi(nodes)).sum(axis=1)
        # Phi at the base edges, Phi(0) = 0
        cum = np.concatenate([[0.0], np.cumsum(panel)])
        self._edge_phi = cum - cum[_P0 // 2]

    @staticmethod
    def _nodes(edges):
        a, b = edges[:-1, None], edges[1:, None]
        half = 0.5 * (b - a)
        return a + half * (_GL_T + 1.0), half * _GL_W

    def dphi(self, eps):
        """Phi' = 2a/b^2 = 2N tanh(u/2): bounded by 2N, free of under/overflow."""
        return 2.0 * self.N * np.tanh(0.5 * log_ratio(self.model, eps))

    def phi(self, eps):
        eps = np.asarray(eps, dtype=float)
        flat = eps.ravel()
        k = np.clip(np.searchsorted(_BASE_EDGES, flat, side="right") - 1, 0, _P0 - 1)
        a = _BASE_EDGES[k]
        half = 0.5 * (flat - a)
        sub = a[:, None] + half[:, None] * (_GL_T + 1.0)
        part = (half[:, None] * _GL_W * self.dphi(sub)).sum(axis=1)
        return (self._edge_phi[k] + part).reshape(eps.shape)

    def log_m(self, eps, phi=None):
        """log of the speed density m = 2 exp(Phi) / b^2 (= 2 x unnormalized p)."""
        if phi is None:
            phi = self.phi(eps)
        return math.log(2.0) + phi - log_noise_squared(self.model, eps)

    def panels(self, forced, relevant, max_dphi=_MAX_DPHI, max_panels=_MAX_PANELS):
        """Edges of composite panels: the base panels split at the ``forced`` points,
        then each panel that ``relevant(edges, phi, log_m)`` marks (phi, log_m at its
        edges and nodes, one row per panel) is cut into equal parts across which Phi
        changes by at most ``max_dphi``: exp(Phi) then varies by <= e^4 on a panel and
        the 16-point rule and the spectral integration are accurate to ~1e-13. Panels
        that cannot contribute (log-integrand > 80 below the dominant part) stay whole,
        which keeps the cost ~independent of N."""
        edges = np.unique(np.concatenate([_BASE_EDGES, np.asarray(forced, float)]))
        nodes, w = self._nodes(edges)
        pts = np.concatenate([edges[:-1, None], nodes, edges[1:, None]], axis=1)
        ph = self.phi(pts)
        lm = self.log_m(pts, ph)
        keep = relevant(edges, ph, lm)
        span = ph.max(axis=1) - ph.min(axis=1)
        parts = np.where(keep, np.maximum(1, np.ceil(span / max_dphi)), 1).astype(np.int64)
        if parts.sum() > max_panels:
            raise ValueError(f"Fokker-Planck quadrature needs {parts.sum()} panels "
                             f"(> {max_panels}); N times the barrier is too large")
        a, b = edges[:-1], edges[1:]
        k = np.repeat(np.arange(a.size), parts)
        j = np.arange(k.size) - np.repeat(np.cumsum(parts) - parts, parts) + 1
        inner = a[k] + (b[k] - a[k]) * (j / parts[k])
        inner[j == parts[k]] = b[k][j == parts[k]]  # keep the edges exact
        return np.concatenate([edges[:1], inner])

    def quadrature(self, edges):
        """Nodes, weights, Phi and log m on the composite panels."""
        x, w = self._nodes(edges)
        ph = self.phi(x)
        return x, w, ph, self.log_m(x, ph)


_CUTOFF = 80.0  # contributions below exp(-80) of the dominant one are irrelevant
# The outer integral of the MFPT also keeps panels within this much more of its own
# maximum (log M(z) is estimated by the running maximum of log m, up to log widths)
_OUTER_MARGIN = 40.0


def log_normalization(d, max_dphi=_MAX_DPHI, cutoff=_CUTOFF):
    def relevant(edges, ph, lm):
        return lm.max(axis=1) > lm.max() - cutoff
    edges = d.panels([], relevant, max_dphi)
    x, w, ph, lm = d.quadrature(edges)
    return float(logsumexp(lm + np.log(w))) - math.log(2.0)  # Z = int exp(Phi)/b^2


def log_fp_mfpt_up(d, x0, y, max_dphi=_MAX_DPHI, cutoff=_CUTOFF):
    """log T for x0 < y with reflection at -1/2:
    T = int_{x0}^{y} dz exp(-Phi(z)) M(z),  M(z) = int_{-1/2}^{z} m(w) dw."""

    def relevant(edges, ph, lm):
        inner = lm.max(axis=1) > np.maximum.accumulate(lm.max(axis=1)) - cutoff
        inside = (edges[:-1] >= x0) & (edges[1:] <= y)
        # log M(z) is about the running maximum of log m (up to log widths)
        g = -ph + np.maximum.accumulate(lm.max(axis=1))[:, None]
        gmax = g.max(axis=1)
        outer = inside & (gmax > gmax[inside].max() - cutoff - _OUTER_MARGIN)
        return inner | outer

    edges = d.panels([x0, y], relevant, max_dphi)
    edges = edges[edges <= y]
    x, w, ph, lm = d.quadrature(edges)
    # M at the panel edges (cumulative), then inside each panel by spectral integration
    lpanel = logsumexp(lm + np.log(w), axis=1)
    ledge = np.concatenate([[-np.inf], np.logaddexp.accumulate(lpanel)[:-1]])
    c = lm.max(axis=1, keepdims=True)
    half = w.sum(axis=1, keepdims=True) / 2.0  # = half-width of the panel
    part = half * (np.exp(lm - c) @ _GL_S.T)
    with np.errstate(divide="ignore"):
        lpart = np.log(np.maximum(part, 0.0)) + c
    logM = np.logaddexp(ledge[:, None], lpart)
    outer = edges[:-1] >= x0
    vals = (np.log(w) - ph + logM)[outer]
    return float(logsumexp(vals))
