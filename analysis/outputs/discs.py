"""Outputs built on the disc simulation: Fig. 2 (the simulated column beside the theory),
Fig. 3 (eps against h from the theories, the hopping chain and the discs, with a critical
height from each), Fig. 4 (eps(t) of the discs beside the hopping chain and Langevin)
and the three-way cross-check."""

import math

from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter
import numpy as np
import pandas as pd

from reduced.chain.exact.critical import BINDER_LIMIT

from ..figures import profiles_figure
from ..stages import output
from ..studies.disc_statistics import binder_crossing
from ..studies.theory import profile_nbar, system_of
from ..style import MARKERS, time_label


@output("profiles_with_discs", needs=("profile_full", "profile_const", "profile_granular", "disc_profile"),
        doc="n(z), T(z): disc simulation against the paper's theory, constant T and granular hydrodynamics "
            "(paper Fig. 2)")
def _write_profiles_discs(values, out, settings):
    s = system_of(settings)
    sim = values["disc_profile"]
    tab = sim["table"]
    z = tab.z.to_numpy()
    full, const = values["profile_full"]["table"], values["profile_const"]["table"]
    gran = values["profile_granular"]["table"]
    both = tab.rename(columns={"n": "n_sim", "T": "T_sim"})
    both["n_full"] = np.interp(z, full.z, full.n)
    both["T_full"] = np.interp(z, full.z, full["T"])
    both["n_const"] = np.interp(z, const.z, const.n)
    inside = z >= gran.z.iloc[0]  # granular heights are disc centres, from z = r
    both["n_granular"] = np.where(inside, np.interp(z, gran.z, gran.n), np.nan)
    both["T_granular"] = np.where(inside, np.interp(z, gran.z, gran["T"]), np.nan)
    out.table(both, "profiles_discs.csv")
    nbar = profile_nbar(settings, s)
    z_max = float(full.z.iloc[-1])
    out.figure(profiles_figure(full, const, simulation=tab[(tab.z <= z_max) & (tab.n > 0)], granular=gran,
                               title=f"column profiles, Nbar = {nbar:g}, e = {s.e:g}, r = {s.r:g}, v_b = {s.v_b:g}"),
               "fig2_profiles_discs")
    dz = float(z[1] - z[0])
    mass = float(tab.n.sum() * dz)
    sel = (z > 0.1) & (z <= min(1.0, z_max)) & (tab.n.to_numpy() > 0)
    err = {name: float(np.max(np.abs(both[f"n_{name}"][sel] / both.n_sim[sel] - 1))) for name in ("full", "granular")}
    g = values["profile_granular"]
    return (f"Simulated column: {sim['pair_collisions']} pair collisions in {sim['cpu_time']:.1f} s CPU "
            f"(seed {sim['seed']}); its density integrates to {mass:.2f} = Nbar {nbar:g} x {sim['captured']:.4f} "
            f"(the fraction inside the binned height). Largest relative error of n(z) for 0.1 < z <= 1: paper's "
            f"theory {err['full']:.2f}, granular hydrodynamics {err['granular']:.2f}; the granular temperature has "
            f"its minimum T = {g['T_min']:.4f} at z = {g['z_min']:.3f} (the density-gradient heat flux).")


@output("fig3", needs=("bifurcation_full", "bifurcation_simplified", "hopping_sweep", "disc_sweep", "fig3_chains"),
        doc="eps against h: full and simplified theory, the hopping chain (paper's, granular and windowed rates, "
            "exact) and the discs (paper Fig. 3)")
def _write_fig3(values, out, settings):
    full, simp = values["bifurcation_full"], values["bifurcation_simplified"]
    hop, disc, chains = values["hopping_sweep"], values["disc_sweep"], values["fig3_chains"]
    out.table(hop["table"], "fig3_hopping.csv")
    out.table(pd.concat([c["table"].assign(rates=name) for name, c in chains.items()], ignore_index=True),
              "fig3_chains.csv")
    dt = disc["table"]
    out.table(dt, "fig3_discs.csv")
    win_se, disc_se = chains["windowed"].get("h_c_se", np.nan), _disc_h_c_se(dt)
    crit = pd.DataFrame({"source": ["full theory", "simplified theory", "hopping chain, paper's rates (exact, Binder)",
                                    "hopping chain, granular rates (exact, Binder)",
                                    "hopping chain, windowed rates (exact, Binder)", "disc simulation (Binder)"],
                         "h_c": [full["h_c"], simp["h_c"], hop["h_c"], chains["granular"]["h_c"],
                                 chains["windowed"]["h_c"], disc["h_c"]],
                         "h_c_se": [0.0, 0.0, 0.0, 0.0, win_se, disc_se]})
    out.table(crit, "fig3_critical.csv")
    fig = Figure(figsize=(5.8, 4.2), layout="constrained")
    ax = fig.subplots()
    ht = hop["table"]
    _theory_branches(ax, full, simp, min(ht.h.min(), dt.h.min()))
    ax.plot(ht.h, ht.mean_abs, "--", color="C1", label=f"hopping chain (paper's rates), exact <|eps|>")
    for name, color, mk in (("granular", "C3", "s"), ("windowed", "C4", "D")):
        t = chains[name]["table"]
        if "mean_abs_se" in t:   # the windowed chain's error from its rates' errors
            ax.errorbar(t.h, t.mean_abs, yerr=2 * t.mean_abs_se, fmt=mk + ":", color=color, ms=4, capsize=2,
                        label=f"hopping chain, {name} rates, exact <|eps|> (2 SE of its rates)")
        else:
            ax.plot(t.h, t.mean_abs, mk + ":", color=color, ms=4, label=f"hopping chain, {name} rates, exact <|eps|>")
    ax.errorbar(dt.h, dt.mean_abs, yerr=2 * dt.mean_abs_se, fmt="o", color="k", ms=4, capsize=2,
                label=f"discs, time-averaged |eps| (2 SE), N = {disc['N']}")
    for h_c, color in ((full["h_c"], "C0"), (simp["h_c"], "C2"), (hop["h_c"], "C1"), (chains["granular"]["h_c"], "C3"),
                       (chains["windowed"]["h_c"], "C4"), (disc["h_c"], "k")):
        if np.isfinite(h_c):
            ax.axvline(h_c, color=color, lw=0.6, ls=":")
    ax.set_xlabel("slit height h  [L]")
    ax.set_ylabel("<|eps|>")
    ax.set_xlim(min(ht.h.min(), dt.h.min()), max(ht.h.max(), dt.h.max()))
    ax.set_ylim(-0.01, 0.52)  # eps* = 0 stays visible above the axis
    ax.legend(loc="upper left")
    ax.set_title("asymmetry against slit height; dotted: critical heights")
    out.figure(fig, "fig3_eps_vs_h")
    se = lambda r: f" +- {r.h_c_se:.4f}" if r.h_c_se > 0 and np.isfinite(r.h_c) else ""  # noqa: E731
    diff, diff_se = chains["windowed"]["h_c"] - disc["h_c"], math.hypot(win_se, disc_se)
    gap = (f" Windowed chain minus discs: {diff:+.4f} +- {diff_se:.4f} ({abs(diff) / diff_se:.1f} of its errors)."
           if np.isfinite(diff) and diff_se > 0 else "")
    gap += _mean_abs_comparison(chains["windowed"]["table"], dt)
    return ("Critical heights: " + "; ".join(f"{r.source}: {r.h_c:.4f}{se(r)}" for r in crit.itertuples()) +
            " (errors: the windowed chain's from its rates' errors, for the ensemble by a jackknife over its "
            "batches, for held windows by resampling each rate; the discs' from their Binder cumulants' "
            "jackknife errors over blocks of time, by resampling)." + gap +
            f" Disc runs: {int(dt.pair_collisions.sum())} pair collisions in {dt.cpu_time.sum():.1f} s CPU "
            f"(seed {disc['seed']}). The finite-N heights use the Binder cumulant crossing U* = {BINDER_LIMIT:.4f}.")


def _theory_branches(ax, full, simp, h_min):
    """The theories' stable eps* > 0 from their critical heights (the simplified one from
    its dense exact branch), and their common stable state eps* = 0 below them once."""
    st = full["table"][(full["table"].eps > 0) & full["table"].stable].sort_values("h")
    ax.plot(np.r_[full["h_c"], st.h], np.r_[0.0, st.eps], "-", color="C0", label="full theory: stable eps* > 0")
    ax.plot(simp["branch"].h, simp["branch"].eps, ":", color="C2", lw=1.6, label="simplified theory: stable eps* > 0")
    h_top = max(full["h_c"], simp["h_c"])
    ax.plot([min(h_min, simp["h_c"]), h_top], [0.0, 0.0], "-", color="0.4", lw=2.0, zorder=1,
            label="both theories: stable eps* = 0 below their h_c")


def _mean_abs_comparison(chain, discs):
    """<|eps|> of the windowed chain against the discs, height by height, in units of the
    two errors combined."""
    if "mean_abs_se" not in chain:
        return ""
    m = chain.merge(discs, on="h", suffixes=("_chain", "_discs"))
    z = (m.mean_abs_chain - m.mean_abs_discs) / np.hypot(m.mean_abs_se_chain, m.mean_abs_se_discs)
    if not np.isfinite(z).any():
        return ""
    i = int(np.nanargmax(np.abs(z)))
    return (f" <|eps|> of the windowed chain against the discs (chain - discs over both errors): "
            + ", ".join(f"h = {h:g}: {v:+.1f}" for h, v in zip(m.h, z)) +
            f"; within 2 at {int(np.sum(np.abs(z) < 2))} of {len(z)} heights, largest at h = {m.h.iloc[i]:g} "
            f"({m.mean_abs_chain.iloc[i]:.4f} +- {m.mean_abs_se_chain.iloc[i]:.4f} against "
            f"{m.mean_abs_discs.iloc[i]:.4f} +- {m.mean_abs_se_discs.iloc[i]:.4f}).")


def _disc_h_c_se(dt, resamples=200):
    """Standard error of the discs' Binder critical height: their cumulants resampled
    as Gaussians with their jackknife errors (fixed seed), the crossing found again."""
    if len(dt) < 2:
        return float("nan")
    rng = np.random.default_rng(7)
    U, se = dt.binder.to_numpy(), dt.binder_se.to_numpy()
    found = [binder_crossing(dt.h, pd.Series(U + se * rng.standard_normal(len(dt)))) for _ in range(resamples)]
    found = np.asarray(found, float)
    return float(np.nanstd(found, ddof=1)) if np.isfinite(found).sum() > 1 else float("nan")


@output("fig4", needs=("fig4_runs",),
        doc="eps(t) of the discs beside hopping-model and Langevin trajectories (paper Fig. 4)")
def _write_fig4(values, out, settings):
    v = values["fig4_runs"]
    rows = [(name, t, e) for name, (t, e) in v["trajectories"].items()]
    out.table(pd.concat([pd.DataFrame({"source": name, "t": t, "eps": e}) for name, t, e in rows], ignore_index=True),
              "fig4_eps.csv")
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for k, (ax, (name, t, e)) in enumerate(zip(axes, rows)):
        ax.plot(t, e, lw=0.6, color=f"C{k}")
        ax.set_ylabel("eps")
        ax.set_ylim(-0.5, 0.5)
        ax.set_title(name)
    axes[-1].set_xlabel(time_label())
    out.figure(fig, "fig4_eps_t")
    return (f"N = {v['N']} discs at h = {v['h']} in compartments of width W = {v['W']}: the paper lowers N "
            f"for this figure; keeping Nbar = N/W = {v['N'] / v['W']:g} keeps mu = {v['mu']:.3f} and the "
            f"flux per disc of Fig. 3 while the fluctuations grow as N^(-1/2). Within-state std of eps over the "
            f"second half: " + ", ".join(f"{k} {x:.4f}" for k, x in v["late_std"].items()) +
            f"; exact chain {v['exact_std']:.4f}, linear noise {v['lna_std']:.4f}, paper's formula "
            f"[4N(mu-4)]^(-1/2) = {v['paper_std']:.4f}, the same with the full theory's mu_c = {v['mu_c']:.3f} in "
            f"place of 4: {v['shifted_std']:.4f}.")


_WINDOW_METHOD = {
    "reflect": "held in windows of n_left (a held compartment adapts to its occupation, which a free run only "
               "passes through: docs/physics.md, 'Predictive rates')",
    "ensemble": "a weighted ensemble of free runs in bins of n_left (no window, no reflection)"}


@output("crosscheck", needs=("crosscheck", "crosscheck_flux", "crosscheck_memory"),
        doc="discs against the hopping chain (paper's, granular, windowed and same-run rates) and Langevin")
def _write_crosscheck(values, out, settings):
    df = values["crosscheck"]
    flux = values["crosscheck_flux"]
    mem = values["crosscheck_memory"]
    out.table(df, "crosscheck.csv")
    out.table(flux, "crosscheck_flux.csv")
    out.table(mem, "crosscheck_memory.csv")
    parts = []
    for m, g in df.groupby("model", sort=False):
        ok = int(np.sum((np.abs(g.z_mean_abs) < 3) & (np.abs(g.z_std) < 3)))
        tau = ", ".join(f"{r.tau_ratio:.3g} +- {r.tau_ratio * r.tau_ratio_rel_se:.2g}" for r in g.itertuples()
                        if np.isfinite(r.tau_ratio))   # significant digits: ratios span 1e-3..10
        parts.append(f"- {m}: within 3 SE in both <|eps|> and the std at {ok} of {len(g)} heights; largest |z| "
                     f"{g.z_mean_abs.abs().max():.1f} in <|eps|> and {g.z_std.abs().max():.1f} in the std"
                     + (f"; tau_int(discs)/tau_int(chain) = {tau}" if tau else ""))
    heights = ", ".join(f"{h:g}" for h in df.h.unique())
    text = ("Differences disc - model in units of their standard error (the discs' from their integrated "
            "autocorrelation times for <|eps|>, batch means for the std, and for the windowed "
            "chain its own error from the errors of its rates: for the ensemble a jackknife over its batches, "
            "for held windows by resampling each rate), at h = "
            f"{heights}; one row per height and model in crosscheck.csv, and F(N_side) of every route in "
            "crosscheck_flux.csv:\n\n" + "\n".join(parts) + "\n\n"
            "The paper's rates carry the error of its column theory; the granular rates that of Navier-Stokes "
            "hydrodynamics at a floor Knudsen number of 0.1-0.7 (reduced.theory.granular); the windowed rates are "
            f"measured in other disc runs, {_WINDOW_METHOD[settings['windowed']['method']]} "
            "(analysis.studies.windowed), so their "
            "moments are a prediction; for the rates measured in the same runs agreement in the static moments "
            "is nearly an identity, and the test of the Markov assumption (uncorrelated slit passages) is the "
            "autocorrelation time ratio. The Langevin equation adds the diffusion approximation.\n\n"
            + _memory_text(mem))
    fig = Figure(figsize=(13.0, 3.6), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    _memory_panel(c, mem)
    first = df.drop_duplicates("h")
    a.errorbar(first.h, first.disc_mean_abs, yerr=2 * first.disc_mean_abs_se, fmt="ko", ms=4, capsize=2,
               label="discs (2 SE)")
    for k, (m, g) in enumerate(df.groupby("model", sort=False)):
        a.plot(g.h, g.model_mean_abs, MARKERS[k + 1] + "--", color=f"C{k}", ms=4, label=m)
        if np.isfinite(g.tau_ratio).any():
            b.errorbar(g.h, g.tau_ratio, yerr=g.tau_ratio * g.tau_ratio_rel_se, fmt=MARKERS[k + 1], color=f"C{k}",
                       capsize=2, label=m)
    b.axhline(1.0, color="k", lw=0.6)
    a.set_xlabel("slit height h  [L]")
    a.set_ylabel("<|eps|>")
    a.set_title("time-averaged asymmetry")
    b.set_xlabel("slit height h  [L]")
    b.set_ylabel("tau_int(discs) / tau_int(chain)")
    b.set_title("integrated autocorrelation time, ratio")
    b.set_yscale("log")
    handles, labels = a.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7)
    out.figure(fig, "crosscheck")
    out.figure(_flux_figure(flux), "crosscheck_flux")
    return text


def _memory_text(mem):
    last = mem[mem.dt == mem.dt.max()]
    dt = f"{mem.dt.max():g}"
    vals = "; ".join(f"h = {r.h:g}: discs {r.disc_R:.3f} +- {r.disc_R_se:.3f}, chain {r.windowed_chain_R:.3f} "
                     f"(z {(r.disc_R - r.windowed_chain_R) / r.disc_R_se:.1f})" for r in last.itertuples())
    return ("The Markov assumption at short lags (crosscheck_memory.csv): R(dt) = Var[n_left(t + dt) - n_left(t)] "
            "/ (nu dt), nu the slit crossings per unit time, is 1 for independent passages at dt -> 0 and falls as "
            "the drift pulls n_left back; for the chain it is exact (reduced.chain.exact.increment_variance_ratio), for "
            f"the discs measured (error over run pieces). At dt = {dt}: {vals}. Where the discs' R lies below the "
            "chain's with the same mean rates, their passages are anticorrelated beyond what N_side carries: a "
            "disc that has crossed is likelier to cross back before it mixes into its compartment.")


def _memory_panel(ax, mem):
    for k, (h, g) in enumerate(mem.groupby("h", sort=False)):
        ax.errorbar(g.dt, g.disc_R, yerr=2 * g.disc_R_se, fmt=MARKERS[k % len(MARKERS)], color=f"C{k}", ms=4,
                    capsize=2, label=f"discs, h = {h:g} (2 SE)")
        ax.plot(g.dt, g.windowed_chain_R, "-", color=f"C{k}", lw=1, label=f"chain, windowed rates, h = {h:g}")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xscale("log")
    lags = np.unique(mem.dt.to_numpy(float))
    ax.set_xticks(lags, [f"{x:g}" for x in lags])   # the lags themselves, no crowded minor labels
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("lag dt  [(L/g)^1/2]")
    ax.set_ylabel("Var[n_left(t + dt) - n_left(t)] / (nu dt)")
    ax.set_title("memory of slit passages")
    ax.legend(fontsize=6)


def _log_band(r):
    """(n, lower, upper) of the 2 SE band of measured rates on a log axis: F exp(-+2 SE/F)
    (the error of ln F, so that the band stays positive where SE ~ F), broken (NaN) where
    occupations are missing (free runs visit two separate states; a band across the gap
    would draw rates that were never measured)."""
    n = r.N_side.to_numpy(float)
    F = r.F.to_numpy(float)
    w = 2.0 * r.F_err.to_numpy(float) / F
    gap = np.flatnonzero(np.diff(n) > 1) + 1
    n, lo, hi = (np.insert(a, gap, np.nan) for a in (n, F * np.exp(-w), F * np.exp(w)))
    return n, lo, hi


def _flux_figure(flux):
    """F(N_side) of every route at each height, measured ones with their 2 SE band."""
    hs = list(dict.fromkeys(flux.h))
    fig = Figure(figsize=(4.0 * min(len(hs), 4), 3.6 * ((len(hs) + 3) // 4)), layout="constrained")
    axes = np.atleast_1d(fig.subplots((len(hs) + 3) // 4, min(len(hs), 4), sharey=True)).ravel()
    styles = {"paper's theory": ("C0", "-"), "granular theory": ("C1", "--"), "windowed discs": ("C2", None),
              "free discs (same runs)": ("k", None)}
    for ax, h in zip(axes, hs):
        g = flux[flux.h == h]
        for route, (color, ls) in styles.items():
            r = g[g.route == route].sort_values("N_side")
            if ls is not None:
                ax.plot(r.N_side, r.F, ls, color=color, label=route)
            else:
                n, lo, hi = _log_band(r)
                ax.fill_between(n, lo, hi, color=color, alpha=0.25, lw=0)
                ax.plot(r.N_side, r.F, ".", color=color, ms=3, label=f"{route} (2 SE band)")
        ax.set_yscale("log")
        ax.set_xlabel("N_side (discs of the emitting compartment)")
        ax.set_title(f"h = {h:g}")
    axes[0].set_ylabel("slit flux F  [discs per (L/g)^1/2]")
    axes[0].legend(loc="lower right", fontsize=6)
    for ax in axes[len(hs):]:
        ax.set_visible(False)
    return fig
