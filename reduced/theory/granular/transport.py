"""Navier-Stokes transport coefficients of inelastic smooth hard discs (d = 2).

In a column at rest (no flow) only three enter: the heat flux and the cooling rate

    q = -kappa dT/dz - mu dn/dz,        (energy loss per area and time) = n T zeta,

with ``m = 1``, ``T = <v^2>/2``, disc diameter ``sigma = 2 r`` and area fraction
``phi = pi r^2 n``. Each is written as a dimensionless coefficient times the elastic
dilute unit of the first Sonine approximation:

    eta0   = sqrt(T / pi) / (2 sigma)        (shear viscosity of elastic discs),
    nu0    = n T / eta0 = 2 sigma n sqrt(pi T),
    kappa0 = d (d + 2) / (2 (d - 1)) eta0 = 4 eta0 = sqrt(T / pi) / r,
    zeta   = nu0 zeta*,   kappa = kappa0 kappa*,   mu = (T kappa0 / n) mu*.

``kappa0`` is the paper's conductivity ``kappa T^(1/2)`` with ``kappa = pi^(-1/2) / r``,
and ``n T zeta`` at phi -> 0, alpha -> 1 is its loss ``D n^2 T^(3/2)``,
``D = 4 pi^(1/2) r (1 - e)``, to first order in 1 - e (paper, after eq. equ).

Sources (standard first Sonine approximation, written for general dimension d there and
evaluated here at d = 2):

* dilute gas: J. J. Brey, J. W. Dufty, C. S. Kim and A. Santos, PRE 58, 4638 (1998)
  (BDKS), with the fourth cumulant ``a2`` of the homogeneous cooling state of
  T. P. C. van Noije and M. H. Ernst, Granular Matter 1, 57 (1998);
* Enskog corrections (contact value chi, collisional transfer): V. Garzo and J. W. Dufty,
  PRE 59, 5895 (1999) (GD99), who write ``c = 2 a2``. Their d = 3 expressions are the
  ones coded in MFIX (kinetic theory "GD_99"); we checked our d-dimensional reading
  against them at d = 3 term by term (``tests/theory/granular/test_transport.py`` does it).

What is derived rather than read: the general-d coefficient of the collisional term
``-2^(d-1)/(d+2) phi chi (1 + phi/2 dln chi/dphi)(1+alpha)[...]`` of mu_k* and the constant
4/3 inside its bracket are our d-generalisation of the d = 3 form (the term changes mu* by
about 1% at the densest floor of the goal range). In the elastic limit the conductivity is
Gass's Enskog result for hard discs, ``kappa* = 1/chi + 3 phi + (9/4 + 4/pi) chi phi^2``
(D. M. Gass, J. Chem. Phys. 54, 1898 (1971)); mu* vanishes there, as it must.

The functions use plain arithmetic, so the same source runs on numpy arrays and inside
the numba kernels of the column solver.
"""

import math

from numba.extending import register_jitable

from .eos import check_alpha, check_phi, contact_chi, dlnchi, pstar

D = 2  # the discs' dimension; the private formulas take d so that tests can check d = 3


@register_jitable
def _c(alpha, d):
    """GD99's ``c = 2 a2``: the fourth cumulant of the homogeneous cooling state in the
    first Sonine approximation (van Noije and Ernst 1998; BDKS eq. for a2), d = 2:
    ``a2 = 16 (1-a)(1-2a^2) / (9 + 24 d - a (41 - 8 d) + 30 (1-a) a^2)``."""
    return 32.0 * (1.0 - alpha) * (1.0 - 2.0 * alpha * alpha) / (
        9.0 + 24.0 * d - alpha * (41.0 - 8.0 * d) + 30.0 * (1.0 - alpha) * alpha * alpha)


@register_jitable
def zeta_star(phi, alpha, d):
    """Cooling rate ``zeta / nu0 = (d+2)/(4d) chi (1 - a^2)(1 + 3 c / 32)`` (BDKS for
    chi = 1; GD99 zeta_0* with the Enskog factor chi)."""
    return (d + 2.0) / (4.0 * d) * contact_chi(phi) * (1.0 - alpha * alpha) * (1.0 + 3.0 * _c(alpha, d) / 32.0)


@register_jitable
def _nu_kappa_star(phi, alpha, d):
    """Collision frequency of the heat flux in the first Sonine approximation (BDKS nu_2*,
    GD99 nu_kappa*): ``(1+a)/d chi [(d-1)/2 + 3 (d+8)(1-a)/16 + (4 + 5d - 3(4-d) a) c/1024]``."""
    return (1.0 + alpha) / d * contact_chi(phi) * (
        (d - 1.0) / 2.0 + 3.0 * (d + 8.0) * (1.0 - alpha) / 16.0
        + (4.0 + 5.0 * d - 3.0 * (4.0 - d) * alpha) * _c(alpha, d) / 1024.0)


@register_jitable
def _kappa_k_star(phi, alpha, d):
    """Kinetic part of the conductivity (GD99; BDKS ``(d-1)/d (1 + 2 a2)/(nu_2* - 2 zeta*)``
    at phi = 0):
    ``(d-1)/d [1 + c + 3 2^(d-3)/(d+2) phi chi (1+a)^2 (2a - 1 + (1+a) c/2)] / (nu_kappa* - 2 zeta*)``."""
    c = _c(alpha, d)
    x = phi * contact_chi(phi)
    num = 1.0 + c + 3.0 * 2.0 ** (d - 3) / (d + 2.0) * x * (1.0 + alpha) ** 2 * (
        2.0 * alpha - 1.0 + 0.5 * (1.0 + alpha) * c)
    return (d - 1.0) / d * num / (_nu_kappa_star(phi, alpha, d) - 2.0 * zeta_star(phi, alpha, d))


@register_jitable
def kappa_star(phi, alpha, d):
    """Thermal conductivity ``kappa / kappa0`` (GD99): kinetic part times the collisional
    transfer factor ``1 + 3 2^(d-2)/(d+2) phi chi (1+a)``, plus the collisional part
    ``2^(2d+1) (d-1) / ((d+2)^2 pi) phi^2 chi (1+a)(1 + 7 c/32)``."""
    c = _c(alpha, d)
    x = phi * contact_chi(phi)
    return (_kappa_k_star(phi, alpha, d) * (1.0 + 3.0 * 2.0 ** (d - 2) / (d + 2.0) * x * (1.0 + alpha))
            + 2.0 ** (2 * d + 1) * (d - 1.0) / ((d + 2.0) ** 2 * math.pi) * phi * x * (1.0 + alpha)
            * (1.0 + 7.0 * c / 32.0))


@register_jitable
def mu_star(phi, alpha, d):
    """Density-gradient coefficient ``mu n / (T kappa0)`` of the heat flux (GD99; BDKS
    ``2 zeta* (kappa* + (d-1) a2/(d zeta*)) / (2 nu_2* - 3 zeta*)`` at phi = 0)::

        mu_k* = 2 / (2 nu_kappa* - 3 zeta*) {zeta* kappa_k* (1 + phi dln chi/dphi)
                + (d-1)/(2d) c d(phi p*)/dphi
                - 2^(d-1)/(d+2) phi chi (1 + phi/2 dln chi/dphi)(1+a)[a(1-a) + (4/3 + a(1-a)) c/4]},
        mu* = mu_k* (1 + 3 2^(d-2)/(d+2) phi chi (1+a)).

    The last term of mu_k* is our d-generalisation of GD99's d = 3 form (module
    docstring)."""
    c = _c(alpha, d)
    chi = contact_chi(phi)
    x = phi * chi
    g = dlnchi(phi)
    zeta = zeta_star(phi, alpha, d)
    # d(phi p*)/d phi, with p* = 1 + 2^(d-2)(1+a) phi chi
    dphi_pp = 1.0 + 2.0 ** (d - 2) * (1.0 + alpha) * x * (2.0 + g)
    mu_k = 2.0 / (2.0 * _nu_kappa_star(phi, alpha, d) - 3.0 * zeta) * (
        zeta * _kappa_k_star(phi, alpha, d) * (1.0 + g)
        + (d - 1.0) / (2.0 * d) * c * dphi_pp
        - 2.0 ** (d - 1) / (d + 2.0) * x * (1.0 + 0.5 * g) * (1.0 + alpha)
        * (alpha * (1.0 - alpha) + 0.25 * (4.0 / 3.0 + alpha * (1.0 - alpha)) * c))
    return mu_k * (1.0 + 3.0 * 2.0 ** (d - 2) / (d + 2.0) * x * (1.0 + alpha))


# -- public, validated ------------------------------------------------------------------

def sonine_a2(alpha):
    """Fourth cumulant ``a2`` of the homogeneous cooling state of hard discs (first
    Sonine approximation; van Noije and Ernst 1998), ``a2 = c / 2``."""
    return 0.5 * _c(check_alpha(alpha), D)


def cooling_rate(phi, alpha):
    """Reduced cooling rate ``zeta* = zeta / nu0`` at area fraction ``phi``."""
    return zeta_star(check_phi(phi), check_alpha(alpha), D)


def conductivity(phi, alpha):
    """Reduced thermal conductivity ``kappa* = kappa / kappa0``."""
    return kappa_star(check_phi(phi), check_alpha(alpha), D)


def density_coefficient(phi, alpha):
    """Reduced density-gradient coefficient ``mu* = mu n / (T kappa0)`` of the heat flux
    ``q = -kappa grad T - mu grad n``; zero for elastic discs."""
    return mu_star(check_phi(phi), check_alpha(alpha), D)


def pressure(phi, alpha):
    """``p / (n T)``; see :func:`reduced.theory.granular.eos.pressure_factor`."""
    return pstar(check_phi(phi), check_alpha(alpha))


__all__ = ["sonine_a2", "cooling_rate", "conductivity", "density_coefficient", "pressure"]
