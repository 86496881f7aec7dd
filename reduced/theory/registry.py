"""Column theories: what a theory's name stands for, in one registry.

A theory says how one compartment's column, holding ``nbar_side`` discs per unit width,
arranges itself under gravity and driving: its stationary density ``n(z)`` and
temperature ``T(z)`` (docs/physics.md, 'The column'). The slit flux, the flux tables, the
flux models, the bifurcation diagram and the critical height take the theory by its name
from :data:`THEORIES`:

- ``"full"``: the hydrodynamic equations (paper eqs. equ, Q, bound), solved by
  ``reduced.theory.profile.solve_profile``;
- ``"simplified"``: the constant-temperature column of paper eq. (const)
  (``reduced.theory.profile.constant_temperature_profile``), whose flux is the one behind
  eq. (dte) and whose control parameter is mu of eq. (mu).

Extension contract. A module adds a theory with :func:`register` (``"granular"`` is
expected from ``reduced.theory.granular``). ``profile(system, nbar_side, *, q_second_term)``
must return an object with the interface of ``reduced.theory.profile.Profile``:

- ``n(z)``, ``T(z)``, ``p(z)``, ``q(z)``, ``log_n(z)``: arrays of the shape of ``z``
  (heights >= 0; ``log_n`` finite where ``n`` underflows);
- ``T0``, ``T_top``: floor and asymptotic temperature; ``success``, ``message``.

It may ignore ``q_second_term`` (the simplified theory keeps only the first term of Q
by construction) but must accept it. A theory may give its own effusion,
``log_emission(system, profile, h)`` (default: ``S n(h) sqrt(T(h) / 2 pi)``).

A theory whose flux out of a compartment also depends on the receiving neighbour's load
(coupled hydrodynamics, ``"granular"``) sets ``coupled=True`` and gives
``log_flux_pair(system, nbar_from, nbar_to, h, *, q_second_term)`` and
``flux_model(system, N, h, *, cache)``, a two-compartment flux model whose
``log_rate(n) == log_rate_pair(n, N - n)``. Its ``profile`` is the isolated column
(no slit), which is what the one-sided functions (a slit flux without the other
compartment's load, flux tables) then use; they say so.

The built-in theories register themselves from the modules that solve them
(:data:`PROVIDERS`), imported the first time a theory is asked for, so the registry
imports no theory and nothing heavy.
"""

from dataclasses import dataclass
import importlib
from typing import Callable, Optional

from reduced.core.validation import choice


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
    flux_model : callable, optional
        ``flux_model(system, N, h, *, cache=True)``: the two-compartment flux model of a
        coupled theory.
    log_emission : callable, optional
        ``log_emission(system, profile, h)``: ln of the discs per unit time leaving the
        column through the slit at h (default: the point effusion of ``reduced.theory.flux``).
    """

    name: str
    profile: Callable
    doc: str
    coupled: bool = False
    log_flux_pair: Optional[Callable] = None
    flux_model: Optional[Callable] = None
    log_emission: Optional[Callable] = None


THEORIES = {}
# where each theory registers itself, imported on first use (the registry imports no theory)
PROVIDERS = {"full": "reduced.theory.profile", "simplified": "reduced.theory.profile",
             "granular": "reduced.theory.granular"}


def register(theory):
    """Add ``theory`` (a :class:`Theory`) to :data:`THEORIES` under its name; a name may
    be registered once."""
    if not isinstance(theory, Theory):
        raise ValueError(f"theory must be a reduced.theory.registry.Theory, got {theory!r}")
    if theory.name in THEORIES:
        raise ValueError(f"theory {theory.name!r} is already registered")
    if theory.coupled and (theory.log_flux_pair is None or theory.flux_model is None):
        raise ValueError(f"theory {theory.name!r} is coupled but gives no log_flux_pair or flux_model")
    THEORIES[theory.name] = theory
    return theory


def names():
    """Every theory name: those of :data:`PROVIDERS`, then any other registered one."""
    return tuple(PROVIDERS) + tuple(k for k in THEORIES if k not in PROVIDERS)


def get(theory):
    """The :class:`Theory` called ``theory`` (its provider is imported if need be;
    ``ValueError`` naming it and the known names otherwise)."""
    name = choice("theory", theory, names())
    if name not in THEORIES:
        importlib.import_module(PROVIDERS[name])
    return THEORIES[name]


def one_sided(theory):
    """The theory ``theory``, refused if its flux depends on both compartments."""
    entry = get(theory)
    if entry.coupled:
        raise ValueError(f"theory {theory!r} couples the two compartments: its flux needs both loads "
                         f"(give the other compartment's load, or use its flux model)")
    return entry


__all__ = ["Theory", "THEORIES", "PROVIDERS", "register", "names", "get", "one_sided"]
