"""The paper's profile case (Eggers 1999, Fig. 2): N = 320 discs in one column of width
1.6, r = 0.01, e = 0.95, v_b = 0.149, g = m = 1 (Nbar = 200)."""

from reduced.core.system import System

from .simulation import Simulation


def paper_profile_case(*, N=320, W=1.6, r=0.01, e=0.95, v_b=0.149, t_warmup=300.0,
                       t_average=2000.0, rng=0, dz=0.02, height=6.0, progress=True,
                       **kwargs):
    """Time-averaged density and temperature profile of the paper's Fig. 2 column.

    Parameters
    ----------
    N, W, r, e, v_b : float
        The case (defaults: the paper's).
    t_warmup, t_average : float
        Simulated time discarded, then averaged over (profiles sampled every 0.1).
    rng : seed of the initial state.
    dz, height : float
        Bin width and extent of the profile (``height`` well above the gas).
    progress : bool
        Progress bars.
    **kwargs
        Passed on to :class:`Simulation` (e.g. ``tc``, ``v_elastic``).

    Returns
    -------
    pandas.DataFrame
        Columns z, n (discs per unit area; its integral over z is N / W), T, Tx, Tz,
        samples; ``df.attrs`` holds the run's :attr:`Simulation.info`, its counts and
        ledger, and the fraction of disc-samples inside the profile.
    """
    system = System(r=r, e=e, v_b=v_b, g=1.0, W=W)
    T0 = min(system.T_inf(N / W), 100 * v_b ** 2)
    sim = Simulation(system, N, 0.0, mode="column", rng=rng, T0=T0, profile_dz=dz,
                     profile_height=height, **kwargs)
    sim.run(t=t_warmup, progress=progress)
    sim.reset_averages()
    sim.run(t=t_average, progress=progress)
    df = sim.profiles().drop(columns="side")
    df.attrs.update(info=sim.info, counts=sim.counts, ledger=sim.ledger,
                    captured=float(df.n.sum() * dz * W / N))
    return df


__all__ = ["paper_profile_case"]
