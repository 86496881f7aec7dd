"""The ``stiff`` scene: every component on extreme inputs, each cell accurate or refused.

Cases (issue 6): mu up to 20, N from 2 to 1e6, e from 0.5 to 0.9999, the slit near the
floor and near the top of the gas, a slit much smaller than a disc, dt large against the
relaxation time. Each cell runs one component on one case and is

- ``accurate``: its answer was checked against an independent reference (another code
  path, a linear-algebra solution, an asymptotic limit valid there, a conservation law)
  and the measured error is below the cell's stated tolerance;
- ``refused``: the component raised ``ValueError`` (including ``ProfileError``) or
  ``FloatingPointError``; the message is recorded;
- ``WRONG``: neither; an answer outside its tolerance, i.e. a silent wrong answer. The
  scene's test asserts there is none.

The disc simulation (``particles``) is checked through its exact balances and the
equilibrium effusion law; N = 1e6 discs is not attempted (memory and run time), nor mu,
which the event-driven run does not take as an input.

Every cell records its run time. Cells are plain functions returning
``(error, tolerance, reference)``; add one by decorating it with :func:`cell`.
"""

import math
import time

import numpy as np
import pandas as pd

from reduced import System
from reduced.chain import exact, gillespie, langevin
from reduced.chain.exact.reference import exact_value
from reduced.core.estimators import batch_means, mfpt_estimate
from reduced.theory.bifurcation import critical_height, eps_leading_order, simplified_root
from reduced.theory.flux import HydroFlux, log_slit_flux
from reduced.theory.models import SimplifiedFlux
from reduced.theory.profile import constant_temperature_profile, solve_profile

from ..scene import Field, register_section, seed_field
from ..stages import stage
from .common import relaxation_time

REFUSALS = (ValueError, FloatingPointError)
CELLS = []
register_section("stiff", {
    "quick": Field("bool", True, "skip the slow cells"),
    "seed": seed_field(10, "seed of the cells' random streams (one child per cell)"),
}, "every component on extreme inputs")


def cell(component, case, *, slow=False, expect="accurate"):
    """Register a cell function ``f(rng) -> (error, tolerance, reference)``; ``slow``
    cells run only in the full variant (``stiff.quick = false``); ``expect`` is the status
    the cell must have ("accurate" or "refused"), so that a cell which starts refusing,
    or starts answering where it should refuse, shows."""
    if expect not in ("accurate", "refused"):
        raise ValueError(f"expect must be 'accurate' or 'refused', got {expect!r}")

    def deco(func):
        CELLS.append((component, case, slow, expect, func))
        return func
    return deco


# ---------------------------------------------------------------- profile solver

def _balances(system, nbar, prof):
    """Mass and energy balance of a profile by our own quadrature in z (not the
    solver's): int n dz = nbar, int D n^2 T^(3/2) dz = Q (docs/physics.md, 'The column')."""
    H = prof.T_top / system.g
    z = np.concatenate([np.linspace(0.0, prof.z_range[1], 20001)[:-1],
                        prof.z_range[1] + np.linspace(0.0, 60.0 * H, 4001)])
    n, T = prof.n(z), prof.T(z)
    mass = np.trapezoid(n, z) / nbar - 1.0
    Q = prof.n0 * (system.v_b * prof.T0 + math.sqrt(2.0 / math.pi) * system.v_b ** 2 * math.sqrt(prof.T0))
    energy = np.trapezoid(system.D * n * n * T ** 1.5, z) / Q - 1.0
    return max(abs(mass), abs(energy))


def _profile_cell(e, N):
    s = System(e=e)
    nbar = N / s.W / 2.0  # one side of a symmetric state
    prof = solve_profile(s, nbar)
    return _balances(s, nbar, prof), 1e-5, "own trapezoid quadrature of the mass and energy balances"


@cell("profile solver", "e = 0.9999, N = 360")
def _p1(rng):
    return _profile_cell(0.9999, 360)


@cell("profile solver", "e = 0.9999 against constant T (its e -> 1 limit), N = 360")
def _p2(rng):
    s = System(e=0.9999)
    nbar = 360 / s.W / 2
    prof, const = solve_profile(s, nbar), constant_temperature_profile(s, nbar)
    lam = s.column_parameter(nbar)
    # T(0) differs from T_inf by the conduction correction O(lambda) and the second Q term
    # O(v_b / sqrt(T)); both small here
    err = abs(prof.T_top / const.T0 - 1.0)
    return err, 10 * lam + 4 * s.v_b / math.sqrt(const.T0), "constant-temperature solution, tolerance O(lambda, v_b/sqrt(T))"


@cell("profile solver", "e = 0.5, N = 360 (cold, dense)")
def _p3(rng):
    return _profile_cell(0.5, 360)


@cell("profile solver", "e = 0.95, N = 2 (hot, tall)")
def _p4(rng):
    return _profile_cell(0.95, 2)


@cell("profile solver", "e = 0.95, N = 1e6 (dense)", expect="refused")
def _p5(rng):
    return _profile_cell(0.95, 10 ** 6)


# ---------------------------------------------------------------- flux table

def _interp_cell(system, N, h):
    """HydroFlux interpolates its table (between integer n, and between 1024 nodes for
    N > 1024): compare with profiles solved directly at points between the nodes."""
    m = HydroFlux(system, N, h, cache=False)
    n = np.array([1.37, N * 0.3141, N * 0.5 + 0.5, N * 0.8713])
    direct = log_slit_flux(system, n / system.W, h)
    err = float(np.max(np.abs(m.log_rate(n) - direct) / np.maximum(1.0, np.abs(direct))))
    return err, 1e-5, "profiles solved directly between the table's nodes; error of ln F relative to max(1, \
|ln F|), the measure of HydroFlux.interpolation_error"


def _flux_cells(N, slow):
    """The slit at the floor, 30 and 1e4 scale heights up (n(h) ~ e^-1e4 underflows; the
    table works in log space). N > 1024 exercises the interpolated table (slow)."""
    s = System()

    def scale_height():
        return solve_profile(s, N / 2 / s.W).T_top / s.g

    @cell("flux table", f"h = 1e-6 (slit at the floor), N = {N}", slow=slow)
    def _floor(rng):
        return _interp_cell(s, N, 1e-6)

    @cell("flux table", f"h = 30 scale heights (top of the gas), N = {N}", slow=slow)
    def _top(rng):
        return _interp_cell(s, N, 30.0 * scale_height())

    @cell("flux table", f"h = 1e4 scale heights (n(h) underflows double), N = {N}", slow=slow)
    def _beyond(rng):
        return _interp_cell(s, N, 1e4 * scale_height())


_flux_cells(100, slow=False)
_flux_cells(2000, slow=True)


@cell("flux table", "slit S = 1e-4, 1/200 of a disc diameter: F proportional to S")
def _f4(rng):
    small, ref = System(S=1e-4), System(S=0.1)
    nb = np.array([10.0, 100.0, 300.0])
    d = log_slit_flux(small, nb, 0.5) - log_slit_flux(ref, nb, 0.5)
    return float(np.max(np.abs(d - math.log(1e-3)))), 1e-12, "effusion F = S n sqrt(T/2pi) is linear in S"


# ---------------------------------------------------------------- bifurcation

@cell("bifurcation", "simplified root at mu = 20")
def _b1(rng):
    root = simplified_root(20.0)
    fp = max(p.eps for p in exact.fixed_points(SimplifiedFlux(10 ** 6, 20.0)) if p.stable)
    return abs(root - fp), 1e-9, "zero of the chain's log-rate ratio (reduced.chain.exact.fixed_points)"


@cell("bifurcation", "simplified root at mu = 4 + 1e-10")
def _b2(rng):
    mu = 4.0 + 1e-10
    root = simplified_root(mu)
    # the root ~ sqrt(mu - 4) is ill-conditioned: one ulp of mu moves it by ulp/(2(mu-4)) relative
    cond = np.spacing(mu) / (2.0 * (mu - 4.0))
    return abs(root / eps_leading_order(mu) - 1.0), 100 * cond + (mu - 4.0), \
        "leading order sqrt(3(mu-4)/16), exact as mu -> 4 (tolerance: conditioning of the root, O(mu-4))"


@cell("bifurcation", "full critical height at e = 0.9999 against simplified")
def _b3(rng):
    s = System(e=0.9999)
    nbar = 360 / s.W
    hf, hs = critical_height(s, nbar, theory="full"), critical_height(s, nbar, theory="simplified")
    lam = s.column_parameter(nbar / 2)
    T = s.T_inf(nbar / 2)
    return abs(hf / hs - 1.0), 10 * lam + 10 * s.v_b / math.sqrt(T), \
        "simplified theory, its e -> 1 limit (tolerance O(lambda, v_b/sqrt(T)))"


@cell("bifurcation", "full critical height at e = 0.5")
def _b4(rng):
    s = System(e=0.5)
    nbar = 360 / s.W
    hc = critical_height(s, nbar, theory="full")
    # independent: the symmetric state's flux slope d ln F / d ln Nbar_side vanishes there
    d = 1e-4
    lf = [log_slit_flux(s, nbar / 2 * (1 + k * d), hc) for k in (-1, 1)]
    slope = (lf[1] - lf[0]) / (2 * d)
    return abs(slope), 1e-4, "central difference of ln F at Nbar/2 (vanishes at h_c)"


# ---------------------------------------------------------------- exact formulas

def _generator(model):
    ld, lu = model.log_rates()
    N = model.N
    Q = np.zeros((N + 1, N + 1))
    for n in range(N + 1):
        if n > 0:
            Q[n, n - 1] = math.exp(ld[n])
        if n < N:
            Q[n, n + 1] = math.exp(lu[n])
        Q[n, n] = -Q[n].sum()
    return Q


@cell("exact formulas", "N = 2, mu = 20: stationary law and MFPT")
def _e1(rng):
    m = SimplifiedFlux(2, 20.0)
    Q = _generator(m)
    # stationary law: null vector of Q^T; MFPT 2 -> 0: solve Q_sub tau = -1 on {1, 2}
    w, v = np.linalg.eig(Q.T)
    pi = np.real(v[:, np.argmin(np.abs(w))])
    pi /= pi.sum()
    tau = np.linalg.solve(Q[1:, 1:], -np.ones(2))
    err_pi = np.max(np.abs(exact.stationary_distribution(m) - pi))
    err_t = abs(exact.mfpt(m, 2, 0) / tau[1] - 1.0)
    return max(err_pi, err_t), 1e-10, "dense linear algebra on the 3-state generator"


@cell("exact formulas", "N = 1e6, mu = 6: within-state std")
def _e2(rng):
    m = SimplifiedFlux(10 ** 6, 6.0)
    std = exact.well_moments(m, +1, split="halves").std
    lna = math.sqrt(exact.linear_noise_variance(m))
    return abs(std / lna - 1.0), 1e-3, "linear-noise approximation, exact to O(1/N)"


def _log_mfpt_against_wkb(N, mu):
    """Relative gap between the exact log MFPT (well to saddle) and its WKB asymptotics."""
    m = SimplifiedFlux(N, mu)
    e = exact.fixed_points(m)[-1].eps
    lt = exact.log_mfpt(m, int(round(N * (0.5 + e))), N // 2)
    wkb = exact.log_kramers_mfpt(m, "saddle") + N * (exact.wkb_barrier(m) - exact.fp_barrier(m))
    return abs(lt / wkb - 1.0)


@cell("exact formulas", "N = 1e6, mu = 6: log MFPT")
def _e3(rng):
    return _log_mfpt_against_wkb(10 ** 6, 6.0), 1e-5, "WKB asymptotics (well to saddle), exact as N -> inf"


@cell("exact formulas", "N = 1e4, mu = 20: MFPT overflows double", expect="refused")
def _e4(rng):
    m = SimplifiedFlux(10 ** 4, 20.0)
    T = exact.mfpt(m, 9900, 100)
    return abs(math.log(T) - exact.log_mfpt(m, 9900, 100)), 1e-9, "log_mfpt"


@cell("exact formulas", "N = 1e4, mu = 20: log MFPT")
def _e5(rng):
    return _log_mfpt_against_wkb(10 ** 4, 20.0), 1e-3, "WKB asymptotics (well to saddle)"


@cell("exact formulas", "N = 1e6, mu = 20: Fokker-Planck within-state std")
def _e7(rng):
    m = SimplifiedFlux(10 ** 6, 20.0)
    fp = exact_value(m, "well_std", of="diffusion")
    lna = math.sqrt(exact.linear_noise_variance(m))
    return abs(fp / lna - 1.0), 1e-3, "linear-noise approximation, exact to O(1/N)"


@cell("exact formulas", "N = 2e3, mu = 20: Fokker-Planck MFPT")
def _e6(rng):
    m = SimplifiedFlux(2000, 20.0)
    e = exact.fixed_points(m)[-1].eps
    lt = exact.log_fp_mfpt(m, e, 0.0)
    kr = exact.log_kramers_mfpt(m, "saddle")
    return abs(lt / kr - 1.0), 1e-3, "Kramers asymptotics of the same diffusion"


# ---------------------------------------------------------------- Gillespie

def _ssa_mean_abs(model, t_end, dts, rng, **kw):
    r = gillespie.simulate(model, t_end, dts, n_replicas=2, rng=rng, eps_in=None, **kw)
    est, se = batch_means(r.eps, "mean_abs", n_batches=20, discard=20)
    ex = exact.stationary_moments(model).mean_abs
    return abs(est - ex), 4 * se, "exact chain <|eps|>, tolerance 4 batch-means SE"


@cell("Gillespie", "N = 2, mu = 5: stationary <|eps|>")
def _g1(rng):
    return _ssa_mean_abs(SimplifiedFlux(2, 5.0), 2e4, 1.0, rng)


@cell("Gillespie", "N = 2, mu = 20: MFPT from n_left = 2 to 0, ~ 1e8")
def _g1b(rng):
    # all discs on one side are left at rate F(2) = 4 e^-20: switching is rare but cheap to simulate
    m = SimplifiedFlux(2, 20.0)
    T = exact.mfpt(m, 2, 0)
    r = gillespie.simulate(m, 300 * T, 3 * T, n_replicas=2, rng=rng, eps_in=0.25)
    fp = mfpt_estimate(r.switching)
    est, se, count = fp.mfpt, fp.stderr, fp.count
    return abs(est - T), 4 * se, f"exact MFPT {T:.3g}, tolerance 4 SE ({count} residences)"


@cell("Gillespie", "N = 1e6, mu = 6, tau-leap")
def _g2(rng):
    m = SimplifiedFlux(10 ** 6, 6.0)
    tau, _ = relaxation_time(m)
    r = gillespie.simulate(m, 400 * tau, tau, n_replicas=2, rng=rng, method="tau-leap", tau_error=0.03, eps_in=None)
    est, se = batch_means(r.eps, "well_std", n_batches=20, discard=20)
    ex = exact.well_moments(m, +1, split="halves").std
    # tau-leaping biases the variance by ~ +tau_error/2 (reduced.chain.gillespie), the std by half that
    return abs(est / ex - 1.0), 0.03 / 4 * 2 + 4 * se / ex, "exact chain std; tolerance documented bias + 4 SE"


@cell("Gillespie", "N = 1e6, t_end beyond double range", expect="refused")
def _g3(rng):
    gillespie.simulate(SimplifiedFlux(10 ** 6, 6.0), 1e300, 1e299, rng=rng)
    return np.inf, 0.0, "must refuse"


@cell("Gillespie", "N = 1e4, mu = 20")
def _g4(rng):
    m = SimplifiedFlux(10 ** 4, 20.0)
    tau, _ = relaxation_time(m)
    r = gillespie.simulate(m, 400 * tau, tau, n_replicas=2, rng=rng, eps_in=None)
    est, se = batch_means(r.eps, "well_std", n_batches=20, discard=20)
    ex = exact.well_moments(m, +1, split="halves").std
    return abs(est - ex), 4 * se, "exact chain std, tolerance 4 SE"


# ---------------------------------------------------------------- Langevin

def _langevin_std(model, frac, rng, method="weak2", n_relax=400, n_grid=2 ** 14):
    tau, _ = relaxation_time(model)
    dt = frac * tau
    r = langevin.simulate(model, n_relax * tau, dt, dt * max(1, round(0.5 / frac)), method=method, n_replicas=2,
                          rng=rng, eps_in=None, n_grid=n_grid)
    est, se = batch_means(r.eps, "well_std", n_batches=20, discard=20)
    ex = exact_value(model, "well_std", of="diffusion")
    bias = {"em": 0.5 * frac, "weak2": frac ** 2}[method]  # relative, on the std (measured weak orders)
    return abs(est / ex - 1.0), bias + 4 * se / ex, "Fokker-Planck std; tolerance discretization bias + 4 SE"


@cell("Langevin", "dt = 10 relaxation times (EM)", expect="refused")
def _l1(rng):
    return _langevin_std(SimplifiedFlux(200, 6.0), 10.0, rng, method="em")


@cell("Langevin", "dt = 2 relaxation times (weak2)", expect="refused")
def _l2(rng):
    return _langevin_std(SimplifiedFlux(200, 6.0), 2.0, rng)


@cell("Langevin", "N = 1e6, mu = 6")
def _l3(rng):
    return _langevin_std(SimplifiedFlux(10 ** 6, 6.0), 0.1, rng)


@cell("Langevin", "N = 200, mu = 20 (EM, dt = 0.02 tau at the well, far beyond the stiff middle)", expect="refused")
def _l4(rng):
    return _langevin_std(SimplifiedFlux(200, 20.0), 0.02, rng, method="em")


@cell("Langevin", "N = 1e6, mu = 20, default drift table", expect="refused")
def _l4b(rng):
    return _langevin_std(SimplifiedFlux(10 ** 6, 20.0), 0.05, rng)


@cell("Langevin", "N = 1e6, mu = 20, n_grid = 2^19")
def _l4c(rng):
    return _langevin_std(SimplifiedFlux(10 ** 6, 20.0), 0.05, rng, n_grid=2 ** 19)


@cell("Langevin", "N = 2, mu = 5")
def _l5(rng):
    m = SimplifiedFlux(2, 5.0)
    r = langevin.simulate(m, 2000.0, 1e-3, 0.5, method="weak2", n_replicas=2, rng=rng, eps_in=None)
    est, se = batch_means(r.eps, "mean_abs", n_batches=20, discard=20)
    ex = exact_value(m, "mean_abs", of="diffusion")
    return abs(est - ex), 4 * se + 0.01, "Fokker-Planck <|eps|> (reflecting walls), tolerance 4 SE + wall-reflection bias"


# ---------------------------------------------------------------- disc simulation

def _disc_ledger_error(sim, pz0):
    """The event-driven run's exact balances, from its ledger (docs/physics.md, 'The disc simulation'): energy change =
    floor input - collisional loss, and floor + slit-edge impulse - N m g t = change of
    the total vertical momentum (from snapshots). Relative to the floor's input."""
    L = sim.ledger
    pz = float(sim.snapshot().vz.sum())
    e_err = abs(L["energy_change"] - (L["floor_energy_in"] - L["collisional_loss"])) / max(L["floor_energy_in"], 1e-300)
    p_err = abs(L["floor_impulse"] + L["edge_impulse"] - L["N_m_g"] * L["time"] - (pz - pz0)) / L["floor_impulse"]
    return max(e_err, p_err)


def _disc_run(system, N, h, rng, **run):
    from particles import Simulation
    sim = Simulation(system, N, h, rng=rng)
    pz0 = float(sim.snapshot().vz.sum())
    sim.run(progress=False, **run)
    return _disc_ledger_error(sim, pz0), 1e-9, "exact energy and momentum balances of the run (ledger, snapshots)"


@cell("disc simulation", "e = 1, static floor, N = 50: energy conservation")
def _d1(rng):
    from particles import Simulation
    sim = Simulation(System(e=1.0), 50, 0.3, rng=rng, static_floor=True, T0=0.5)
    E0 = sim.energy()
    sim.run(t=500, progress=False)
    return abs(sim.energy() / E0 - 1.0), 1e-9, "conservation of kinetic + potential energy"


@cell("disc simulation", "slit S = 0.002 (a tenth of a disc diameter): effusion rate")
def _d2(rng):
    from particles import Simulation
    s = System(e=1.0, S=0.002)
    sim = Simulation(s, 50, 0.3, rng=rng, static_floor=True, T0=0.5, sample_dt=0.5)
    sim.run(t=200, progress=False)
    sim.reset_averages()
    sim.run(t=20000, progress=False)
    if not sim.max_slit_offset < s.S / 2:
        return np.inf, 0.0, "a centre crossed outside the slit"
    p = sim.profiles()
    # equilibrium with an elastic static floor: Maxwellian at T, barometric n(z);
    # the effusion rate of each side is S n_side(h) sqrt(T / 2 pi) (docs/physics.md, 'The slit flux')
    F_ref, crossings = 0.0, int(sim.crossings().query("side == 'both'").crossings.sum())
    for side, d in p.groupby("side"):
        dz = d.z.iloc[1] - d.z.iloc[0]
        T = float((d["T"] * d.samples).sum() / d.samples.sum())
        nbar_side = float(d.n.sum() * dz)
        F_ref += s.S * nbar_side * s.g / T * math.exp(-s.g * sim.h / T) * math.sqrt(T / (2 * math.pi))
    F = crossings / sim.ledger["time"]
    rel_se = 1.0 / math.sqrt(max(crossings, 1))
    return abs(F / F_ref - 1.0), 4 * rel_se + 0.03, \
        f"effusion S n(h) sqrt(T/2pi), barometric n; tolerance 4 Poisson SE + 3% density corrections ({crossings} crossings)"


@cell("disc simulation", "slit at the floor, h = S/2", expect="refused")
def _d3(rng):
    from particles import Simulation
    Simulation(System(), 100, System().S / 2, rng=rng)
    return np.inf, 0.0, "must refuse"


@cell("disc simulation", "N = 2, sawtooth floor (no stationary state: the discs heat up)")
def _d4(rng):
    return _disc_run(System(), 2, 0.9, rng, t=20000)


@cell("disc simulation", "e = 0.5, N = 360: dense and inelastic (TC model)")
def _d5(rng):
    return _disc_run(System(e=0.5), 360, 0.9, rng, collisions=200_000)


@cell("disc simulation", "e = 0.9999, N = 360: hot and tall")
def _d6(rng):
    return _disc_run(System(e=0.9999), 360, 0.9, rng, collisions=50_000)


# ---------------------------------------------------------------- the table

def run_cell(component, case, func, rng, expected="accurate"):
    t0 = time.perf_counter()
    try:
        err, tol, ref = func(rng)
        status = "accurate" if np.isfinite(err) and err <= tol else "WRONG"
        msg = ""
    except REFUSALS as exc:
        status, err, tol, ref, msg = "refused", np.nan, np.nan, "", f"{type(exc).__name__}: {exc}"
    return dict(component=component, case=case, status=status, expected=expected, error=err, tolerance=tol,
                reference=ref, message=msg, run_time=time.perf_counter() - t0)


@stage("stiff", reads=("stiff",))
def _stiff(settings, deps, ctx):
    v = settings["stiff"]
    seeds = np.random.SeedSequence(v["seed"]).spawn(len(CELLS))
    rows = [run_cell(c, case, f, ss, expect) for (c, case, slow, expect, f), ss in zip(CELLS, seeds)
            if not (slow and v["quick"])]
    return pd.DataFrame(rows)
