"""Numba kernel of the granular column: the scaled column equations in the mass
coordinate and a Dormand-Prince 5(4) integrator (no validation; see column.py).

State y = (ln n, X, Y) against u = ln s, s = p / p(0) the mass fraction above:

    d ln n / du = (kappa* - r sqrt(pi) nbar^2 s^2 p* X) / (kappa* Z - mu*)
    d ln T / du = 1 - Z d ln n / du                  (T = g nbar s / (n p*))
    dX / du     = 4 r sqrt(pi) zeta* / p* - X (2 + d ln T/du / 2) - sigma(u) / (g nbar^2 s^2 T^(1/2))
    dY / du     = T p* / g                           (heights: z = z_floor + Y(0) - Y(u))

with ``X = q / (g nbar^2 s^2 T^(1/2))`` the scaled heat flux, ``Z = dln(n p*)/dln n`` and
sigma(u) the energy put in per unit u by the slit (uniform on [u_a, u_b], total E). Above
the exobase (u < u_e) the lid is isothermal: ``d ln T/du = 0``, ``d ln n/du = 1/Z``.
"""

import math

from numba import njit
import numpy as np

from .eos import pstar, stiffness
from .transport import kappa_star, mu_star, zeta_star

# the coefficient formulas are register_jitable: one source for numpy and for this kernel
_kappa, _mu, _zeta, _p, _Z = kappa_star, mu_star, zeta_star, pstar, stiffness

# prm slots
ALPHA, R, G, NBAR, MODE, U_A, U_B, E_SRC, U_E = range(9)
N_PRM = 9
MODE_GRANULAR, MODE_DILUTE, MODE_PAPER = 0, 1, 2

SQRT_PI = math.sqrt(math.pi)


@njit(cache=True, error_model="numpy")
def coefficients(phi, prm):
    """(p*, Z, kappa*, mu*, zeta*) at area fraction phi for the prm's mode."""
    alpha = prm[ALPHA]
    mode = int(prm[MODE])
    if mode == MODE_PAPER:
        return 1.0, 1.0, 1.0, 0.0, 1.0 - alpha
    if mode == MODE_DILUTE:
        phi = 0.0
    return _p(phi, alpha), _Z(phi, alpha), _kappa(phi, alpha, 2), _mu(phi, alpha, 2), _zeta(phi, alpha, 2)


@njit(cache=True, error_model="numpy")
def rhs(u, y, prm, out, src, lid):
    r, g, nbar = prm[R], prm[G], prm[NBAR]
    s = math.exp(u)
    n = math.exp(y[0])
    phi = math.pi * r * r * n
    ps, Z, ks, ms, zs = coefficients(phi, prm)
    T = g * nbar * s / (n * ps)
    a = r * SQRT_PI
    s2 = s * s
    if lid:  # collisionless lid above the exobase: isothermal, dissipating
        dln = 1.0 / Z
        dlT = 0.0
    else:
        dln = (ks - a * nbar * nbar * s2 * ps * y[1]) / (ks * Z - ms)
        dlT = 1.0 - Z * dln
    dX = 4.0 * a * zs / ps - y[1] * (2.0 + 0.5 * dlT)
    if src:
        dX -= prm[E_SRC] / (prm[U_B] - prm[U_A]) / (g * nbar * nbar * s2 * math.sqrt(T))
    out[0] = dln
    out[1] = dX
    out[2] = T * ps / g
    return T, phi


# Dormand-Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])


@njit(cache=True, error_model="numpy")
def _step(u, y, k0, h, prm, K, ytmp, src, lid):
    for i in range(3):
        K[0, i] = k0[i]
    for st in range(1, 7):
        for i in range(3):
            acc = y[i]
            for j in range(st):
                acc += h * _A[st, j] * K[j, i]
            ytmp[i] = acc
        rhs(u + _C[st] * h, ytmp, prm, K[st], src, lid)
    # ytmp holds the 5th-order solution (FSAL: K[6] is its derivative)


@njit(inline="always")
def _node(m, u, y, dy, U, Yout, DY):
    """Store node m (u, y and its derivative) of the cubic Hermite interpolant; m + 1."""
    U[m] = u
    for i in range(3):
        Yout[m, i] = y[i]
        DY[m, i] = dy[i]
    return m + 1


@njit(cache=True, error_model="numpy")
def integrate(u_breaks, y0, prm, rtol, scale, h_max, store, U, Yout, DY, max_nodes):
    """Integrate from u_breaks[0] to u_breaks[-1], restarting at every break (the slit's
    source switches on and off there). Returns (status, nodes stored, rhs evaluations,
    y at the end). status 0 ok, 1 too many steps, 2 non-finite state, 3 node buffer full."""
    y = y0.copy()
    k0 = np.empty(3)
    K = np.empty((7, 3))
    ytmp = np.empty(3)
    nfev = 0
    m = 0
    status = 0
    u = u_breaks[0]
    rhs(u, y, prm, k0, False, u < prm[U_E])
    nfev += 1
    if store:
        m = _node(0, u, y, k0, U, Yout, DY)
    h = 1e-3
    steps = 0
    for seg in range(u_breaks.shape[0] - 1):
        u_end = u_breaks[seg + 1]
        if u_end <= u:
            continue
        # the source and the lid switch at breaks: decide them once per segment, so that
        # no stage of a step sees the other side of a discontinuity
        mid = 0.5 * (u + u_end)
        src = prm[E_SRC] != 0.0 and prm[U_A] <= mid <= prm[U_B]
        lid = mid < prm[U_E]
        rhs(u, y, prm, k0, src, lid)
        nfev += 1
        if store and m > 0 and seg > 0:
            # the break again, with this segment's derivative: the interpolant is cubic
            # Hermite per segment, continuous in value, not in slope
            if m >= max_nodes:
                return 3, m, nfev, y
            m = _node(m, u, y, k0, U, Yout, DY)
        while u < u_end:
            steps += 1
            if steps > 200000:
                return 1, m, nfev, y
            h = min(h, h_max)
            last = u + h >= u_end - 1e-14 * max(1.0, abs(u_end))
            if last:
                h = u_end - u
            _step(u, y, k0, h, prm, K, ytmp, src, lid)
            nfev += 6
            err = 0.0
            for i in range(3):
                e = 0.0
                for j in range(7):
                    e += _E[j] * K[j, i]
                e = abs(h * e) / (rtol * (scale[i] + abs(y[i])))
                if e > err:
                    err = e
            bad = not (err == err) or abs(ytmp[0]) > 700.0
            for i in range(3):
                if not (abs(ytmp[i]) < 1e300):
                    bad = True
            if bad:
                if h < 1e-12:
                    return 2, m, nfev, y
                h *= 0.25
                continue
            if err <= 1.0:
                u = u_end if last else u + h
                for i in range(3):
                    y[i] = ytmp[i]
                    k0[i] = K[6, i]
                if store:
                    if m >= max_nodes:
                        return 3, m, nfev, y
                    m = _node(m, u, y, k0, U, Yout, DY)
                fac = 0.9 * err ** -0.2 if err > 1e-10 else 5.0
                h *= min(5.0, max(0.2, fac))
            else:
                h *= max(0.2, 0.9 * err ** -0.25)
    return status, m, nfev, y
