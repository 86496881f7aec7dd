"""Stages of the hydrodynamic theory: the profiles of one column (paper Fig. 2) and the
bifurcation diagram of the two compartments (Fig. 3), in the full and the simplified
theory (``reduced.theory.profile``, ``reduced.theory.bifurcation``)."""

import numpy as np
import pandas as pd

from reduced import System
from reduced.theory.bifurcation import bifurcation_diagram, critical_height, eps_leading_order, simplified_root
from reduced.theory.profile import constant_temperature_profile, solve_profile

from ..scene import Field, positive_float, register_section
from ..stages import stage

register_section("profile", {
    "N": Field("int", 320, "discs in the column (paper Fig. 2: 320)", lo=1),
    "z_max": positive_float(1.5, "top of the tabulated heights"),
    "n_z": Field("int", 151, "number of tabulated heights from 0 to z_max", lo=2, hi=100_000),
}, "one column of the system's width W")


def _heights_rule(b):
    if b["h_max"] is not None and not b["h_min"] < b["h_max"]:
        return f"h_min must be below h_max, got h_min = {b['h_min']!r}, h_max = {b['h_max']!r}"
    return None


register_section("bifurcation", {
    "N": Field("int", 360, "discs in the box, both compartments (paper Fig. 3: 360)", lo=1),
    "h_min": Field("float", 0.0, "lowest slit height (used with h_max)", lo=0.0),
    "h_max": Field("float", None, "highest slit height; unset: heights from 0.3 to 2.5 times the simplified "
                   "critical height, crowding on both critical heights", lo=0.0, lo_open=True),
    "n_h": Field("int", 41, "number of slit heights", lo=2, hi=10_000),
    "n_grid": Field("int", 400, "full theory: nodes of the Nbar_side flux table", lo=16, hi=100_000),
}, "the stationary states against the slit height h", rules=[_heights_rule])


def system_of(settings):
    """The scene's ``reduced.System``."""
    return System(**settings["system"])


def profile_nbar(settings, system):
    """Discs per unit width of the profile's column."""
    return settings["profile"]["N"] / system.W


def _profile_table(prof, z):
    return pd.DataFrame({"z": z, "n": prof.n(z), "T": prof.T(z)})


@stage("profile_full", reads=("system", "profile"))
def _profile_full(settings, deps, ctx):
    s = system_of(settings)
    p = solve_profile(s, profile_nbar(settings, s))
    z = np.linspace(0.0, settings["profile"]["z_max"], settings["profile"]["n_z"])
    return {"table": _profile_table(p, z), "T0": p.T0, "T_top": p.T_top, "mass_residual": p.mass_residual,
            "energy_residual": p.energy_residual, "nbar": p.nbar}


@stage("profile_const", reads=("system", "profile"))
def _profile_const(settings, deps, ctx):
    s = system_of(settings)
    p = constant_temperature_profile(s, profile_nbar(settings, s))
    z = np.linspace(0.0, settings["profile"]["z_max"], settings["profile"]["n_z"])
    return {"table": _profile_table(p, z), "T0": p.T0}


@stage("profile_granular", reads=("system", "profile"))
def _profile_granular(settings, deps, ctx):
    """The granular theory's column (``reduced.theory.granular``, an isolated column): heights of
    disc centres, the floor at z = r."""
    s = system_of(settings)
    p = solve_profile(s, profile_nbar(settings, s), theory="granular")
    z = np.linspace(p.z_range[0], settings["profile"]["z_max"], settings["profile"]["n_z"])
    return {"table": _profile_table(p, z), "T0": p.T0, "T_min": p.T_min, "z_min": p.z_min,
            "mass_residual": p.mass_residual, "energy_residual": p.energy_residual}


def bifurcation_nbar(settings, system):
    return settings["bifurcation"]["N"] / system.W


def _explicit_heights(b):
    return np.linspace(b["h_min"], b["h_max"], b["n_h"]) if b["h_max"] is not None else None


def _crowded(h_c_list, h_s, n):
    """Even spacing plus points crowding in on each critical height, where the branches
    rise like sqrt(h - h_c)."""
    near = np.concatenate([hc * (1.0 + np.geomspace(1e-5, 0.1, 12)) for hc in h_c_list])
    return np.unique(np.concatenate([np.linspace(0.3 * h_s, 2.5 * h_s, n), near]))


def _leading_order(system, nbar, hs):
    h = np.linspace(min(hs), max(hs), 400)
    mu = np.array([system.mu(x, nbar) for x in h])
    up = mu >= 4.0
    return pd.DataFrame({"h": h[up], "mu": mu[up], "eps": eps_leading_order(mu[up])})


def simplified_branch(system, nbar, h_max, n=400):
    """The simplified theory's stable asymmetric state ``eps* > 0`` from its critical
    height to ``h_max``, densely enough to draw (columns h, mu, eps): the exact root
    (``2 eps*`` solves ``x = tanh(mu x / 4)``, eq. dte) at heights spaced evenly in h, and
    at heights spaced evenly in eps* itself, which crowd on h_c where the branch rises
    like sqrt(h - h_c). Inverting the root, ``mu = 4 artanh(x) / x``, and eq. (mu) is
    linear in h: ``h = h_c mu / 4``."""
    h_c = system.h_critical_simplified(nbar)
    if not h_max > h_c:
        return pd.DataFrame({"h": [], "mu": [], "eps": []})
    x_max = 2.0 * simplified_root(system.mu(h_max, nbar))
    x = np.linspace(0.0, x_max, n)[1:]
    h = np.concatenate([[h_c], h_c * np.arctanh(x) / x, np.linspace(h_c, h_max, n)[1:]])
    h = np.unique(np.minimum(h, h_max))
    mu = np.array([system.mu(v, nbar) for v in h])
    return pd.DataFrame({"h": h, "mu": mu, "eps": [simplified_root(m) for m in mu]})


@stage("bifurcation_simplified", reads=("system", "bifurcation"))
def _bif_simplified(settings, deps, ctx):
    s = system_of(settings)
    nbar = bifurcation_nbar(settings, s)
    b = settings["bifurcation"]
    h_s = s.h_critical_simplified(nbar)
    hs = _explicit_heights(b)
    if hs is None:  # from the simplified critical height alone: no profile is solved here
        hs = _crowded([h_s], h_s, b["n_h"])
    return {"table": bifurcation_diagram(s, nbar, hs, theory="simplified"), "leading_order": _leading_order(s, nbar, hs),
            "h_c": critical_height(s, nbar, theory="simplified"), "nbar": nbar,
            "branch": simplified_branch(s, nbar, float(np.max(hs)))}


@stage("bifurcation_full", reads=("system", "bifurcation"))
def _bif_full(settings, deps, ctx):
    s = system_of(settings)
    nbar = bifurcation_nbar(settings, s)
    b = settings["bifurcation"]
    h_f = critical_height(s, nbar, theory="full")
    hs = _explicit_heights(b)
    if hs is None:
        hs = _crowded([s.h_critical_simplified(nbar), h_f], s.h_critical_simplified(nbar), b["n_h"])
    return {"table": bifurcation_diagram(s, nbar, hs, theory="full", n_grid=b["n_grid"]), "h_c": h_f, "nbar": nbar}
