"""Column theories: what a theory's name stands for, in one registry.

A theory says how one compartment's column, holding ``nbar_side`` discs per unit width,
arranges itself under gravity and driving: its stationary density ``n(z)`` and
temperature ``T(z)`` (docs/physics.md, 'The column'). The slit flux, the flux tables, the
flux models, the bifurcation diagram and the critical height take the theory by its name
from :data:`THEORIES`:

- ``"full"``: the hydrodynamic equations (paper eqs. equ, Q, bound), solved by
  ``reduced.hydro.solve_profile``;
- ``"simplified"``: the constant-temperature column of paper eq. (const)
  (``reduced.hydro.constant_temperature_profile``), whose flux is the one behind
  eq. (dte) and whose control parameter is mu of eq. (mu).

Extension contract. A module adds a theory with :func:`register` (``"granular"`` is
expected from ``reduced.granular``). ``profile(system, nbar_side, *, q_second_term)``
must return an object with the interface of ``reduced.hydro.Profile``:

- ``n(z)``, ``T(z)``, ``p(z)``, ``q(z)``, ``log_n(z)``: arrays of the shape of ``z``
  (heights >= 0; ``log_n`` finite where ``n`` underflows);
- ``T0``, ``T_top``: floor and asymptotic temperature; ``success``, ``message``.

It may ignore ``q_second_term`` (the simplified theory keeps only the first term of Q
by construction) but must accept it. A theory whose flux out of a compartment also
depends on the receiving neighbour's load (coupled hydrodynamics) sets ``coupled=True``
and gives ``log_flux_pair(system, nbar_from, nbar_to, h, *, q_second_term)``; the
one-sided functions of ``reduced.flux`` then refuse it by name, and for two compartments
its flux model's ``log_rate(n) == log_rate_pair(n, N - n)``.
"""

from dataclasses import dataclass
from typing import Callable, Optional

from . import hydro
from .validation import choice


@dataclass(frozen=True)
class Theory:
    """One entry of the registry.

    Attributes
    ----------
    name : str
    profile : callable
        ``profile(system, nbar_side, *, q_second_term=True)`` -> an object with the
        ``Profile`` interface (see the module docstring).
    doc : str
        One line: what the theory is, with the paper's equation labels.
    coupled : bool
        The flux from one compartment depends on both compartments' loads.
    log_flux_pair : callable, optional
        ``log_flux_pair(system, nbar_from, nbar_to, h, *, q_second_term=True)`` for a
        coupled theory.
    """

    name: str
    profile: Callable
    doc: str
    coupled: bool = False
    log_flux_pair: Optional[Callable] = None


THEORIES = {}


def register(theory):
    """Add ``theory`` (a :class:`Theory`) to :data:`THEORIES` under its name; a name may
    be registered once."""
    if not isinstance(theory, Theory):
        raise ValueError(f"theory must be a reduced.theories.Theory, got {theory!r}")
    if theory.name in THEORIES:
        raise ValueError(f"theory {theory.name!r} is already registered")
    if theory.coupled and theory.log_flux_pair is None:
        raise ValueError(f"theory {theory.name!r} is coupled but gives no log_flux_pair")
    THEORIES[theory.name] = theory
    return theory


def get(theory):
    """The registered :class:`Theory` called ``theory`` (``ValueError`` naming it and
    the registered names otherwise)."""
    return THEORIES[choice("theory", theory, tuple(THEORIES))]


def one_sided(theory):
    """The registered theory ``theory``, refused if its flux depends on both
    compartments (the one-sided slit flux and flux tables cannot represent it)."""
    entry = get(theory)
    if entry.coupled:
        raise ValueError(f"theory {theory!r} couples the two compartments: its flux needs both loads "
                         f"(use THEORIES[{theory!r}].log_flux_pair)")
    return entry


# looked up at call time, so that reduced.hydro stays the one place a profile is solved
def _full(system, nbar_side, *, q_second_term=True):
    return hydro.solve_profile(system, nbar_side, q_second_term=q_second_term)


def _simplified(system, nbar_side, *, q_second_term=True):
    return hydro.constant_temperature_profile(system, nbar_side)  # first term of Q only (eq. const)


register(Theory("full", _full, "hydrodynamic column, paper eqs. (equ), (Q), (bound)"))
register(Theory("simplified", _simplified, "constant-temperature column, paper eq. (const); mu of eq. (mu)"))

__all__ = ["Theory", "THEORIES", "register", "get", "one_sided"]
