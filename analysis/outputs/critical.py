"""Output of the critical scene: at mu = 4, sqrt(N)<eps^2>, the Binder cumulant and the
relaxation time against N with their limits."""

from matplotlib.figure import Figure

from reduced.chain.exact.critical import BINDER_LIMIT, X2_LIMIT

from ..stages import output


@output("critical", needs=("critical_exact", "critical_sim", "critical_limits"),
        doc="at mu = 4: sqrt(N)<eps^2>, the Binder cumulant and the relaxation time against N, with their limits")
def _write_critical(values, out, settings):
    ce = values["critical_exact"]
    t, lam_s, sim = ce["table"], ce["lambda_s"], values["critical_sim"]
    tau_limit = 1.0 / lam_s
    limits = values["critical_limits"]["limits"]
    for df, name in ((t, "critical_exact.csv"), (sim, "critical_sim.csv"), (limits, "critical_limits.csv")):
        out.table(df, name)

    fig = Figure(figsize=(11.0, 3.6), layout="constrained")
    axs = fig.subplots(1, 3)
    for ax, (q, lim, lab) in zip(axs, [("sqrtN_m2", X2_LIMIT, "sqrt(N) <eps^2>"), ("binder", BINDER_LIMIT, "Binder cumulant"),
                                       ("tau_hops_over_sqrtN", tau_limit, "r_1 tau / sqrt(N)")]):
        ax.semilogx(t.N, t[q], "o-", ms=3, label="exact chain")
        ax.axhline(lim, color="k", lw=0.8, ls="--", label=f"N -> inf: {lim:.5f}")
        ax.set_xlabel("N")
        ax.set_ylabel(lab)
        if q == "sqrtN_m2" and len(sim):
            ax.errorbar(sim.N, sim.estimate, yerr=sim.se, fmt="s", mfc="none", color="k", ms=4, label="Gillespie")
        ax.legend(fontsize=7)
    out.figure(fig, "critical")

    big = t.iloc[-1]
    slope = values["critical_limits"]["tau_growth_exponent"]
    lines = ["At mu = 4 the stationary law tends to p(x) ~ exp(-(8/3) x^4), x = N^(1/4) eps (derivation in "
             "`analysis/studies/critical.py`), giving:",
             f"- sqrt(N)<eps^2> -> Gamma(3/4) / (Gamma(1/4) sqrt(8/3)) = {X2_LIMIT:.6f}; at N = {int(big.N)}: "
             f"{big.sqrtN_m2:.6f};",
             f"- Binder cumulant -> 1 - Gamma(1/4)^2 / (12 Gamma(3/4)^2) = {BINDER_LIMIT:.6f}; at N = {int(big.N)}: "
             f"{big.binder:.6f};",
             f"- relaxation time (exact spectral gap of the chain): r_1 tau / sqrt(N) -> 1/lambda_s = {tau_limit:.6f} "
             f"(lambda_s = {lam_s:.6f} +- {ce['lambda_s_error']:.1e}, the gap of the limiting Fokker-Planck operator); "
             f"at N = {int(big.N)}: {big.tau_hops_over_sqrtN:.6f}. Measured growth r_1 tau ~ N^{slope:.4f} over the three "
             "largest N (predicted 1/2).",
             "", "Approach: value - limit ~ a N^p fitted on the three largest N (`critical_limits.csv`): " +
             ", ".join(f"{q} p = {p:.3f}" for q, p in zip(limits.quantity, limits.measured_exponent)) +
             " (predicted p = -1/2)."]
    if len(sim):
        lines.append(f"Gillespie check of sqrt(N)<eps^2> at N = {list(map(int, sim.N))}: |z| <= {sim.z.abs().max():.2f}.")
    return "\n".join(lines)
