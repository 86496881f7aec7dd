"""Stage of the paper's Fig. 4: eps(t) of the discs beside the hopping chain and the
Langevin equation with the same hydrodynamic rates, and the within-state std of each
against the exact chain, the linear-noise approximation and the paper's formula."""

import math

import numpy as np

from reduced.chain import exact, gillespie, langevin
from reduced.theory.flux import HydroFlux

from ..scene import positive_float, register_section, seed_field
from ..stages import stage
from .discs import disc_settings, run_discs, run_system

register_section("fig4", {
    "t_end": positive_float(2000.0, "duration of each trajectory"),
    "dt_sample": positive_float(1.0, "sampling interval of the trajectories"),
    "dt": positive_float(0.05, "time step of the Langevin equation"),
    "seed": seed_field(11, "seed of the hopping and Langevin trajectories (the discs use [discs] seed)"),
}, "the trajectories of Fig. 4 (one disc run at [discs] h, N)")


def late_std(t, eps):
    """Within-state std of eps over the second half of a trajectory (of |eps| if the
    trajectory sits in one state)."""
    late = eps[t >= 0.5 * t[-1]]
    a = np.abs(late)
    return float(a.std()) if a.mean() > 3 * a.std() else float(late.std())


@stage("fig4_runs", reads=("system", "discs", "fig4"), needs=("bifurcation_full",))
def _fig4_runs(settings, deps, ctx):
    d = disc_settings(settings)
    f = settings["fig4"]
    s = run_system(settings)
    h, N = d["hs"][0], d["N"]
    disc = run_discs(settings, ctx, hs=[h], n_replicas=1, t_warmup=0.0, t_run=f["t_end"],
                     sample_dt=f["dt_sample"])[0]
    model = HydroFlux(s, N, h)
    ss = np.random.SeedSequence(f["seed"]).spawn(2)
    hop = gillespie.simulate(model, f["t_end"], f["dt_sample"], n0=N // 2, rng=ss[0])
    sde = langevin.simulate(model, f["t_end"], f["dt"], f["dt_sample"], method="weak2", eps0=0.0, rng=ss[1])
    mu = s.mu(h, N / s.W)
    mu_c = deps["bifurcation_full"]["h_c"] * mu / h
    traj = {"discs": (disc["t"], disc["eps"]), "hopping model": (hop.t, hop.eps[0]),
            "Langevin (weak2)": (sde.t, sde.eps[0])}
    return {"trajectories": traj, "late_std": {k: late_std(t, e) for k, (t, e) in traj.items()},
            "exact_std": exact.well_moments(model, split="halves").std,
            "lna_std": math.sqrt(exact.linear_noise_variance(model)) if any(
                p.stable and p.eps > 0 for p in exact.fixed_points(model)) else np.nan,
            "paper_std": (4 * N * (mu - 4)) ** -0.5 if mu > 4 else np.nan,
            "shifted_std": (4 * N * (mu - mu_c)) ** -0.5 if mu > mu_c else np.nan,
            "mu": mu, "mu_c": mu_c, "N": N, "h": h, "W": s.W, "seed": f["seed"]}
