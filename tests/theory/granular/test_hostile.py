"""Hostile inputs to the public granular entry points (contract of tests/hostile.py)."""

from hypothesis import given
import pytest

from reduced import System
from reduced.theory.granular import GranularFlux, solve_granular_profile, solve_pair
from reduced.theory.granular.eos import contact_value, pressure_factor
from reduced.theory.granular.transport import conductivity, cooling_rate, density_coefficient

from ...hostile import HOSTILE, hostile_values, meets_contract, small_limits

BOX = System(W=0.8)

PROFILE = dict(system=BOX, nbar=100.0, coefficients="granular", floor="impulse", top="infinity",
               walls=True, z_floor=0.01, check=True)
PAIR = dict(system=BOX, n_left=120.0, n_right=60.0, h=0.9, coefficients="granular",
            floor="impulse", top="infinity", walls=True, coupled=True, tol=1e-8, max_iter=50)


def _profile(**kw):
    args = dict(PROFILE, **kw)
    return solve_granular_profile(args.pop("system"), args.pop("nbar"), **args)


def _pair(**kw):
    args = dict(PAIR, **kw)
    return solve_pair(args.pop("system"), args.pop("n_left"), args.pop("n_right"), args.pop("h"), **args)


@pytest.mark.parametrize("name", sorted(PROFILE))
@HOSTILE
@given(value=hostile_values())
def test_profile_contract(name, value, monkeypatch):
    small_limits(monkeypatch)
    meets_contract(lambda: _profile(**{name: value}), name)


@pytest.mark.parametrize("name", ["n_left", "n_right", "h", "coupled", "tol", "max_iter", "top"])
@HOSTILE
@given(value=hostile_values())
def test_pair_contract(name, value, monkeypatch):
    small_limits(monkeypatch)
    meets_contract(lambda: _pair(**{name: value}), name, seconds=30.0)


@pytest.mark.parametrize("name", ["N", "h"])
@HOSTILE
@given(value=hostile_values())
def test_flux_model_contract(name, value, monkeypatch, tmp_path):
    small_limits(monkeypatch)
    args = dict(system=System(W=0.2), N=8, h=0.9, cache=tmp_path)
    args[name] = value
    meets_contract(lambda: GranularFlux(**args), name, seconds=30.0)


@pytest.mark.parametrize("fn", [contact_value, lambda p: pressure_factor(p, 0.9),
                                lambda p: conductivity(p, 0.9), lambda p: cooling_rate(p, 0.9),
                                lambda p: density_coefficient(p, 0.9)])
@HOSTILE
@given(value=hostile_values())
def test_coefficient_contract(fn, value):
    meets_contract(lambda: fn(value), "phi")
