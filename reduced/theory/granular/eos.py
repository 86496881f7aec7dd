"""Equation of state of inelastic hard discs with Henderson's contact value.

A gas of hard discs of radius r at number density n has area fraction
``phi = pi r^2 n``. The pair correlation at contact is Henderson's

    chi(phi) = (1 - 7 phi / 16) / (1 - phi)^2

(D. Henderson, Mol. Phys. 30, 971 (1975); the contact value used for discs by Jenkins and
Richman, Phys. Fluids 28, 3485 (1985)). Its elastic compressibility factor
``Z = 1 + 2 phi chi = (1 + phi^2/8)/(1-phi)^2`` has the exact second and third virial
coefficients of hard discs and the fourth to 0.2% (``tests/theory/granular/test_eos.py`` checks it
against the published virial series). The Enskog pressure of inelastic smooth discs with
normal restitution alpha is

    p = n T p*(phi),   p* = 1 + 2^(d-2) (1 + alpha) phi chi(phi),   d = 2

(Garzo and Dufty, PRE 59, 5895 (1999), the hydrostatic pressure of their Enskog
Navier-Stokes theory), with the granular temperature ``T = <v^2>/2`` (m = 1).

The functions use plain arithmetic so that the same source serves numpy arrays and the
numba kernels of the column solver (``_column.py``).
"""

from numba.extending import register_jitable

from reduced.core.validation import array, real

#: Area fraction above which the granular theory refuses a column: Henderson's chi and the
#: Enskog-Sonine coefficients are tested for the hard-disc FLUID; discs begin to order near
#: phi = 0.70 (hexatic/solid) and the Enskog theory misses the dense-fluid collective
#: dynamics well before. 0.5 keeps a margin.
MAX_AREA_FRACTION = 0.5


@register_jitable
def contact_chi(phi):
    return (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi))


@register_jitable
def dlnchi(phi):
    """``phi d ln chi / d phi`` (from chi' = (25 - 7 phi) / (16 (1 - phi)^3))."""
    return phi * (25.0 - 7.0 * phi) / ((1.0 - phi) * (16.0 - 7.0 * phi))


@register_jitable
def pstar(phi, alpha):
    return 1.0 + (1.0 + alpha) * phi * contact_chi(phi)


@register_jitable
def stiffness(phi, alpha):
    """``d ln(n p*) / d ln n = 1 + phi p*'(phi) / p*``: the isothermal stiffness that
    converts a pressure gradient into a density gradient."""
    c = contact_chi(phi)
    return 1.0 + (1.0 + alpha) * phi * c * (1.0 + dlnchi(phi)) / (1.0 + (1.0 + alpha) * phi * c)


def check_phi(phi):
    return array("phi", phi, lo=0.0, hi=1.0, hi_open=True, ndim_max=8)


def check_alpha(alpha):
    return real("alpha", alpha, lo=0.0, hi=1.0, lo_open=True)


def contact_value(phi):
    """Henderson's pair correlation at contact ``chi(phi)`` for hard discs, 0 <= phi < 1."""
    return contact_chi(check_phi(phi))


def pressure_factor(phi, alpha):
    """``p / (n T) = 1 + (1 + alpha) phi chi(phi)`` (Enskog pressure, Garzo-Dufty, d = 2);
    for alpha = 1 the compressibility factor of elastic hard discs."""
    return pstar(check_phi(phi), check_alpha(alpha))


def compressibility(phi, alpha):
    """``d ln p / d ln n`` at fixed T."""
    return stiffness(check_phi(phi), check_alpha(alpha))


__all__ = ["contact_value", "pressure_factor", "compressibility", "MAX_AREA_FRACTION"]
