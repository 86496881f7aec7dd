"""Hostile inputs against the public API of the theory: System, the profiles, the slit
flux and its tables, the flux models, the bifurcation, the exact references, the theory
registry and the cache. Each case replaces one argument of a valid baseline call by a
drawn value and asserts the contract of tests/hostile.py (a NaN-free result or a
ValueError/TypeError naming that argument, within a time limit)."""

from hypothesis import given, settings
import numpy as np
import pytest

from reduced import System
from reduced.chain import exact
from reduced.core import cache as disk_cache
from reduced.core.system import count_at_least, count_at_most, eps_of_count, nearest_count
from reduced.theory import registry as theories
from reduced.theory.bifurcation import bifurcation_diagram, critical_height, eps_leading_order, simplified_root
from reduced.theory.flux import HydroFlux, flux_table, log_slit_flux, slit_flux
from reduced.theory.models import SimplifiedFlux, TabulatedFlux
from reduced.theory.profile import constant_temperature_profile, solve_profile

from ..hostile import HOSTILE, hostile_values, meets_contract, small_limits

S = System()
PROFILE = solve_profile(S, 200.0)
CONST = constant_temperature_profile(S, 200.0)
GRID = np.linspace(5.0, 50.0, 6)
TABLE_1 = flux_table(S, GRID, 0.9, cache=False)
TABLE_2 = flux_table(S, GRID, np.array([0.5, 0.9]), cache=False)
MODEL = SimplifiedFlux(10, 5.0)
TAB_MODEL = TabulatedFlux(10, np.arange(1.0, 11.0), np.exp(MODEL.log_rate(np.arange(1.0, 11.0))))
HYDRO = HydroFlux(S, 8, 0.9, cache=False)
LOG_PI = exact.log_stationary_distribution(MODEL)
LOG_UP = MODEL.log_rates()[1]
EPS = np.arange(11) / 10 - 0.5

# (label, function, baseline keyword arguments, arguments to replace, examples per argument)
CASES = [
    ("System", System, dict(r=0.01, e=0.95, v_b=0.149, g=1.0, W=1.6, S=0.1), None, 60),
    ("System.nbar", S.nbar, dict(N=320), None, 60),
    ("System.mu", S.mu, dict(h=0.9, nbar=225.0), None, 60),
    ("System.column_parameter", S.column_parameter, dict(nbar=200.0), None, 60),
    ("System.T_inf", S.T_inf, dict(nbar=200.0), None, 60),
    ("System.h_critical_simplified", S.h_critical_simplified, dict(nbar=200.0), None, 60),
    ("eps_of_count", eps_of_count, dict(n_left=3, N=10), None, 60),
    ("nearest_count", nearest_count, dict(N=10, eps=0.1), None, 60),
    ("count_at_least", count_at_least, dict(N=10, eps=0.1), None, 60),
    ("count_at_most", count_at_most, dict(N=10, eps=0.1), None, 60),
    ("solve_profile", solve_profile, dict(system=S, nbar=200.0, q_second_term=True, check=True), None, 25),
    ("constant_temperature_profile", constant_temperature_profile, dict(system=S, nbar=200.0), None, 60),
    *[(f"Profile.{m}", getattr(PROFILE, m), dict(z=0.3), None, 60) for m in ("n", "T", "p", "q", "log_n")],
    *[(f"ConstantTemperatureProfile.{m}", getattr(CONST, m), dict(z=0.3), None, 60)
      for m in ("n", "T", "p", "q", "log_n")],
    ("slit_flux", slit_flux, dict(system=S, nbar_side=100.0, h=0.9, theory="full", q_second_term=True), None, 25),
    ("log_slit_flux", log_slit_flux, dict(system=S, nbar_side=100.0, h=0.9, theory="simplified",
                                          q_second_term=True), None, 25),
    ("flux_table", flux_table, dict(system=S, nbar_side=GRID[:4], h=0.9, theory="full", q_second_term=True,
                                    cache=False, progress=False), None, 25),
    *[(f"FluxTable.{m}", getattr(t, m), dict(nbar_side=20.0, h=h), None, 60)
      for m in ("log", "__call__", "dlog", "derivative") for t, h in ((TABLE_1, 0.9), (TABLE_2, 0.7))],
    ("FluxTable.at_height", TABLE_2.at_height, dict(j=1), None, 60),
    ("HydroFlux", HydroFlux, dict(system=S, N=6, h=0.9, q_second_term=True, theory="full", cache=False), None, 20),
    ("HydroFlux.log_rate", HYDRO.log_rate, dict(n=3.5), None, 60),
    ("SimplifiedFlux", SimplifiedFlux, dict(N=10, mu=5.0), None, 60),
    ("SimplifiedFlux.log_rate", MODEL.log_rate, dict(n=3.0), None, 60),
    ("TabulatedFlux", TabulatedFlux, dict(N=10, n=np.arange(1.0, 11.0), F=np.arange(1.0, 11.0) ** 2), None, 60),
    ("TabulatedFlux.log_rate", TAB_MODEL.log_rate, dict(n=3.5), None, 60),
    ("bifurcation_diagram", bifurcation_diagram, dict(system=S, nbar=225.0, hs=[0.5, 1.2], theory="simplified",
                                                      q_second_term=True, n_grid=8, cache=False, polish=True), None, 40),
    ("bifurcation_diagram(full)", bifurcation_diagram, dict(system=S, nbar=225.0, hs=[1.2], theory="full",
                                                            q_second_term=True, n_grid=8, cache=False, polish=False),
     ["nbar", "hs", "n_grid", "polish", "q_second_term"], 15),
    ("critical_height", critical_height, dict(system=S, nbar=225.0, theory="simplified", q_second_term=True), None, 40),
    ("critical_height(full)", critical_height, dict(system=S, nbar=225.0, theory="full", q_second_term=True),
     ["nbar", "q_second_term"], 15),
    ("simplified_root", simplified_root, dict(mu=6.0), None, 60),
    ("eps_leading_order", eps_leading_order, dict(mu=6.0), None, 60),
    ("theories.get", theories.get, dict(theory="full"), None, 60),
    ("theories.register", theories.register, dict(theory=theories.THEORIES["full"]), None, 30),
    ("cache.cache_dir", disk_cache.cache_dir, dict(path="somewhere"), None, 60),
    ("cache.make_key", disk_cache.make_key, dict(description={"a": 1.0}), None, 60),
]

# every public function of reduced.chain.exact, on a bistable chain (N = 10, mu = 5)
EXACT = [
    ("log_stationary_distribution", dict(model=MODEL)),
    ("stationary_distribution", dict(model=MODEL)),
    ("stationary_moments", dict(model=MODEL)),
    ("well_moments", dict(model=MODEL, side=1, split="auto")),
    ("log_mfpt", dict(model=MODEL, n_start=2, n_target=8)),
    ("mfpt", dict(model=MODEL, n_start=2, n_target=8)),
    ("log_mfpt", dict(model=MODEL, eps_start=0.3, eps_target=-0.25)),
    ("mfpt", dict(model=MODEL, eps_start=-0.3, eps_target=0.2)),
    ("passage_counts", dict(N=10, n_start=2, n_target=8)),
    ("passage_counts", dict(N=10, eps_start=0.3, eps_target=-0.25)),
    ("drift", dict(model=MODEL, eps=0.1)),
    ("noise_squared", dict(model=MODEL, eps=0.1)),
    ("fp_log_stationary_density", dict(model=MODEL, eps_grid=[-0.2, 0.0, 0.3])),
    ("fp_stationary_density", dict(model=MODEL, eps_grid=[-0.2, 0.0, 0.3])),
    ("log_fp_mfpt", dict(model=MODEL, eps_start=-0.3, eps_target=0.2)),
    ("fp_mfpt", dict(model=MODEL, eps_start=-0.3, eps_target=0.2)),
    ("fixed_points", dict(model=MODEL)),
    ("linear_noise_variance", dict(model=MODEL, eps_star=None)),
    ("leading_order_variance", dict(N=100, mu=5.0)),
    ("paper_std", dict(N=100, mu=5.0)),
    ("wkb_barrier", dict(model=MODEL)),
    ("fp_barrier", dict(model=MODEL)),
    ("log_kramers_mfpt", dict(model=MODEL, target="saddle")),
    ("kramers_mfpt", dict(model=MODEL, target="other_well")),
    ("integrated_autocorrelation_time", dict(model=MODEL, observable="eps")),
    ("increment_variance_ratio", dict(model=MODEL, dt=[0.5, 2.0])),
    ("birth_death_autocorrelation_time", dict(log_pi=LOG_PI, log_up=LOG_UP, f=EPS)),
]
CASES += [(f"exact.{name}", getattr(exact, name), kw, None, 40) for name, kw in EXACT]
PAIRS = [pytest.param(fn, kw, p, n, id=f"{label}-{p}")
         for label, fn, kw, params, n in CASES for p in (params or list(kw))]


def test_every_public_function_of_exact_is_covered():
    functions = {n for n in exact.__all__ if callable(getattr(exact, n)) and n[0].islower()}
    assert functions == {name for name, _ in EXACT}


@pytest.mark.parametrize("fn,baseline,param,examples", PAIRS)
def test_hostile_argument(fn, baseline, param, examples, monkeypatch, tmp_path):
    small_limits(monkeypatch)
    monkeypatch.chdir(tmp_path)  # a drawn cache= string is a folder: keep it out of the checkout
    meets_contract(lambda: fn(**baseline), param)  # the baseline itself is valid

    @settings(HOSTILE, max_examples=examples)
    @given(value=hostile_values())
    def run(value):
        meets_contract(lambda: fn(**{**baseline, param: value}), param)

    run()


# the cases of the reliability audit (issue 11, item 14), each with the argument to name
REPORTED = [
    (lambda: solve_profile(S, 1e-300), "nbar"),             # ended in a scipy error
    (lambda: solve_profile(S, 1e300), "nbar"),              # OverflowError
    (lambda: solve_profile(S, 1e10), "nbar"),               # integrated for ever (lambda = 6e15)
    (lambda: flux_table(S, GRID, [], cache=False), "h"),    # fitpack error
    (lambda: HydroFlux(S, 20, [0.9, 1.0], cache=False), "h"),  # TypeError
    (lambda: SimplifiedFlux(float("inf"), 5), "N"),         # OverflowError not naming N
    (lambda: slit_flux(S, "abc", 0.9), "nbar_side"),
    (lambda: slit_flux("x", 100.0, 0.9), "system"),
    (lambda: slit_flux(S, [10.0, 20.0, 30.0], [0.1, 0.2]), "nbar_side"),  # shapes do not broadcast
    (lambda: critical_height(S, 1e200, theory="simplified"), "nbar"),   # h_c underflows to 0: looped
    (lambda: exact.linear_noise_variance(MODEL, [0.1, 0.2]), "eps_star"),
]


@pytest.mark.parametrize("k", range(len(REPORTED)))
def test_reported_inputs_are_refused_by_name(k):
    call, name = REPORTED[k]
    assert meets_contract(call, name) is None  # refused in time, naming the argument
