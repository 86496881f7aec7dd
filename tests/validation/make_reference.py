"""Make the disc reference data that tests/test_granular_*.py compare the granular
hydrodynamics against (run once; the tests only read the CSVs).

    cd <worktree> && python tests/validation/make_reference.py [column|knudsen|pair|all]

Writes, beside this script:

* ``column_profiles.csv``: one column (``mode="column"``) of width W = 1.6 (the paper's
  Fig. 2 box), e = 0.95, r = 0.01, v_b = 0.149, g = 1, Nbar = N/W in 50..300. Time
  averages of n(z) (discs per unit area of the box, ``Simulation.profiles``
  convention: ``int n dz = N / W``) and T = (<vx^2> + <vz^2>)/2 in bins of 0.02 in the
  CENTRE height z (the floor acts at z = r), with standard errors from the scatter of
  ``BLOCKS`` consecutive blocks.
* ``knudsen_profiles.csv``: the Nbar = 200 column at floor Knudsen numbers 0.18, 0.09,
  0.045 (same dilute shape parameter and temperature scale; ``make_knudsen``), which
  separates Navier-Stokes errors from finite-Knudsen effects.
* ``pair_profiles.csv`` and ``pair_slit.csv``: the two-compartment box of issue 13
  (N = 180, W = 0.8, S = 0.1) at h = 0.7..1.0. The free run visits many occupations;
  a snapshot of all discs every 0.1 time units is booked to the occupation N_left of
  that instant, and occupations are pooled in windows of ``WINDOW`` discs. Per window
  and side: n(z), T(z) in bins of 0.05 (profiles), and in the slit strip
  |z - h| < S/2 (slit file) together with the measured flux through the slit (crossings
  booked to the emitting side's occupation over the time spent there). Standard errors
  are jackknife errors over ``BLOCKS`` consecutive time blocks.

Every run is seeded (the seed is in the file header); the run time is printed.
"""

import math
import sys
import time
from pathlib import Path

import numpy as np

from reduced import System
from particles import Simulation

HERE = Path(__file__).resolve().parent
BLOCKS = 16
WINDOW = 6
MIN_TIME = 100.0   # time units a window must be visited to be reported

COLUMN = dict(W=1.6, e=0.95, nbars=(50, 100, 150, 200, 250, 300), t_warm=500.0,
              t_block=600.0, dz=0.02, z_max=2.0, seed=20240601)
KNUDSEN = dict(ks=(1, 2, 4), t_warm=300.0, t_block=375.0, seed=20240603)
PAIR = dict(N=180, W=0.8, heights=(0.7, 0.8, 0.9, 1.0), t_warm=300.0, t_block=750.0,
            dt=0.1, dz=0.05, z_max=1.5, seed=20240602)


def _header(lines):
    return "".join(f"# {line}\n" for line in lines)


def make_column():
    c = COLUMN
    rows = []
    t_start = time.perf_counter()
    seeds = np.random.SeedSequence(c["seed"]).spawn(len(c["nbars"]))
    for nbar, ss in zip(c["nbars"], seeds):
        system = System(e=c["e"], W=c["W"])
        N = int(round(nbar * c["W"]))
        T0 = min(system.T_inf(N / c["W"]), 100 * system.v_b**2)
        sim = Simulation(system, N, 0.0, mode="column", rng=ss, T0=T0, profile_dz=c["dz"],
                         profile_height=c["z_max"])
        sim.run(t=c["t_warm"], progress=False)
        n_b, T_b, Tx_b, Tz_b = [], [], [], []
        for _ in range(BLOCKS):
            sim.reset_averages()
            sim.run(t=c["t_block"], progress=False)
            df = sim.profiles()
            n_b.append(df.n.values)
            T_b.append(df["T"].values)
            Tx_b.append(df.Tx.values)
            Tz_b.append(df.Tz.values)
            led = sim.ledger
        z = df.z.values
        stats = []
        for blocks in (n_b, T_b, Tx_b, Tz_b):
            a = np.array(blocks)
            stats.append((a.mean(0), a.std(0, ddof=1) / math.sqrt(BLOCKS)))
        for k in range(z.size):
            rows.append((nbar, N, z[k] - 0.5 * c["dz"], z[k] + 0.5 * c["dz"],
                         *[f"{s[0][k]:.6g},{s[1][k]:.3g}" for s in stats]))
        print(f"column Nbar = {nbar}: N = {N}, {sim.counts['pair']} collisions, floor power "
              f"{led['floor_energy_in'] / led['time']:.5g} (v_b g N = {system.v_b * N:.5g}), "
              f"{time.perf_counter() - t_start:.1f} s", flush=True)
    head = _header([
        "Disc reference: one vibrated column (particles.Simulation, mode='column'), made by "
        "tests/validation/make_reference.py",
        f"W = {c['W']}, r = 0.01, e = {c['e']}, v_b = 0.149, g = 1, tc = 1e-5 (defaults); "
        f"seed SeedSequence({c['seed']}).spawn per Nbar",
        f"warm-up {c['t_warm']}, then {BLOCKS} blocks of {c['t_block']} time units; "
        "*_se = std of block means / sqrt(blocks)",
        "z_lo, z_hi: bin of disc CENTRE heights (floor contact at z = r); n: discs per unit "
        "area of the box (int n dz = N/W); T = (Tx + Tz)/2, Tx = <vx^2>, Tz = <vz^2>",
    ])
    text = head + "Nbar,N,z_lo,z_hi,n,n_se,T,T_se,Tx,Tx_se,Tz,Tz_se\n" + "".join(
        f"{r[0]},{r[1]},{r[2]:.4f},{r[3]:.4f},{r[4]},{r[5]},{r[6]},{r[7]}\n" for r in rows)
    (HERE / "column_profiles.csv").write_text(text)
    print(f"column_profiles.csv written, {time.perf_counter() - t_start:.1f} s")


def make_knudsen():
    """The Nbar = 200 column (W = 0.8) and two copies with the same dilute shape parameter
    4 pi r^2 (1-e) nbar^2 and temperature scale (v_b / (r (1-e) nbar))^2 but a floor
    Knudsen number 1/(2 sqrt(2) r nbar) smaller by k = 2 and 4: r/k, 1 - e over k^2,
    v_b/k, k^2 as many discs. Heights scale as 1/k^2, times as 1/k."""
    c = KNUDSEN
    t_start = time.perf_counter()
    rows = []
    seeds = np.random.SeedSequence(c["seed"]).spawn(len(c["ks"]))
    for k, ss in zip(c["ks"], seeds):
        system = System(r=0.01 / k, e=1 - 0.05 / k**2, v_b=0.149 / k, W=0.8)
        N = 160 * k * k
        dz = 0.02 / k**2
        sim = Simulation(system, N, 0.0, mode="column", rng=ss, T0=0.2 / k**2, profile_dz=dz,
                         profile_height=1.0 / k**2)
        sim.run(t=c["t_warm"] / k, progress=False)
        blocks = []
        for _ in range(BLOCKS // 2):
            sim.reset_averages()
            sim.run(t=c["t_block"] / k, progress=False)
            df = sim.profiles()
            blocks.append((df.n.values, df["T"].values))
        n_b = np.array([b[0] for b in blocks])
        T_b = np.array([b[1] for b in blocks])
        se = math.sqrt(len(blocks))
        for j, z in enumerate(df.z.values):
            rows.append(f"{k},{system.r},{system.e},{system.v_b},{N},{z - dz / 2:.6g},{z + dz / 2:.6g},"
                        f"{n_b[:, j].mean():.6g},{n_b[:, j].std(ddof=1) / se:.3g},"
                        f"{T_b[:, j].mean():.6g},{T_b[:, j].std(ddof=1) / se:.3g}\n")
        print(f"knudsen k = {k}: N = {N}, {sim.counts['pair']} collisions, "
              f"{time.perf_counter() - t_start:.1f} s", flush=True)
    head = _header([
        "Disc reference: the Nbar = 200 column (W = 0.8) at floor Knudsen numbers 0.18/k, made by "
        "tests/validation/make_reference.py (make_knudsen)",
        f"r = 0.01/k, e = 1 - 0.05/k^2, v_b = 0.149/k, g = 1, N = 160 k^2; seed "
        f"SeedSequence({c['seed']}).spawn per k; warm-up {c['t_warm']}/k, {BLOCKS // 2} blocks of "
        f"{c['t_block']}/k",
        "z_lo, z_hi: bin of disc CENTRE heights; n per unit area of the box (width W); "
        "T = (<vx^2> + <vz^2>)/2; *_se: std of block means / sqrt(blocks)",
    ])
    (HERE / "knudsen_profiles.csv").write_text(head + "k,r,e,v_b,N,z_lo,z_hi,n,n_se,T,T_se\n" + "".join(rows))
    print(f"knudsen_profiles.csv written, {time.perf_counter() - t_start:.1f} s")


def _pair_run(h, ss, c):
    system = System(W=c["W"])
    N = c["N"]
    nz = int(round(c["z_max"] / c["dz"]))
    # slit strip |z - h| < S/2 as one extra bin
    acc = np.zeros((BLOCKS, N + 1, 2, nz + 1, 3))
    cross = np.zeros((BLOCKS, 2, N + 1))   # crossings by emitting side and its N_side
    occ = np.zeros((BLOCKS, N + 1))        # time at each N_left
    snaps = np.zeros((BLOCKS, N + 1))      # snapshots taken at each N_left
    sim = Simulation(system, N, h, rng=ss, sample_dt=0.0)
    sim.run(t=c["t_warm"], progress=False)
    steps = int(round(c["t_block"] / c["dt"]))
    half_s = system.S / 2
    for b in range(BLOCKS):
        sim.reset_averages()
        for _ in range(steps):
            sim.run(t=c["dt"], progress=False)
            s = sim.snapshot()
            nl = sim.n_left
            snaps[b, nl] += 1
            side = s.side.values
            z = s.z.values
            v2 = np.stack([s.vx.values**2, s.vz.values**2], axis=1)
            k = (z / c["dz"]).astype(np.int64)
            ok = k < nz
            for sd in (0, 1):
                m = ok & (side == sd)
                np.add.at(acc[b, nl, sd, :, 0], k[m], 1.0)
                np.add.at(acc[b, nl, sd, :, 1], k[m], v2[m, 0])
                np.add.at(acc[b, nl, sd, :, 2], k[m], v2[m, 1])
                m = (np.abs(z - h) < half_s) & (side == sd)
                acc[b, nl, sd, nz] += (m.sum(), v2[m, 0].sum(), v2[m, 1].sum())
        cr = sim.crossings()
        for sd, name in enumerate(("left", "right")):
            d = cr[cr.side == name]
            nleft = d.N_side.values if sd == 0 else N - d.N_side.values
            cross[b, sd, nleft] = d.crossings.values
            if sd == 0:
                occ[b, nleft] = d.time.values
    return system, acc, cross, occ, snaps, sim


def _jackknife(num_blocks, den_blocks, fn):
    """Estimate fn(sum num, sum den) and its jackknife SE over the block axis 0."""
    tot_n, tot_d = num_blocks.sum(0), den_blocks.sum(0)
    est = fn(tot_n, tot_d)
    loo = np.array([fn(tot_n - num_blocks[i], tot_d - den_blocks[i]) for i in range(BLOCKS)])
    se = np.sqrt((BLOCKS - 1) / BLOCKS * np.sum((loo - loo.mean(0)) ** 2, axis=0))
    return est, se


def make_pair():
    c = PAIR
    t_start = time.perf_counter()
    seeds = np.random.SeedSequence(c["seed"]).spawn(len(c["heights"]))
    N, W, dz = c["N"], c["W"], c["dz"]
    prof_rows, slit_rows = [], []
    for h, ss in zip(c["heights"], seeds):
        system, acc, cross, occ, snaps, sim = _pair_run(h, ss, c)
        nz = acc.shape[3] - 1
        lo_edges = np.arange(0, N + 1, WINDOW)
        for lo in lo_edges:
            sel = slice(lo, min(lo + WINDOW, N + 1))
            a = acc[:, sel].sum(1)                     # (blocks, side, bin, 3)
            t_occ = occ[:, sel]                       # (blocks, window)
            if t_occ.sum() < MIN_TIME:                 # too rarely visited
                continue
            nl_mean = float((t_occ.sum(0) * np.arange(sel.start, sel.stop)).sum() / t_occ.sum())
            n_snap = snaps[:, sel].sum(1)             # snapshots taken in this window
            if n_snap.sum() == 0:
                continue
            for sd, name in enumerate(("left", "right")):
                cnt = a[:, sd, :, 0]
                sx = a[:, sd, :, 1]
                szz = a[:, sd, :, 2]
                widths = np.full(nz + 1, dz)
                widths[nz] = system.S
                ns = np.broadcast_to(n_snap[:, None], cnt.shape)
                n_est, n_se = _jackknife(cnt, ns, lambda u, v: u / (np.maximum(v, 1e-300) * W * widths))
                T_est, T_se = _jackknife(sx + szz, cnt, lambda u, v: 0.5 * u / np.maximum(v, 1e-300))
                Tz_est, Tz_se = _jackknife(szz, cnt, lambda u, v: u / np.maximum(v, 1e-300))
                n_side_mean = nl_mean if sd == 0 else N - nl_mean
                for k in range(nz):
                    if cnt[:, k].sum() >= 20:
                        prof_rows.append((h, lo, sel.stop - 1, nl_mean, name, n_side_mean, k * dz,
                                          (k + 1) * dz, n_est[k], n_se[k], T_est[k], T_se[k]))
                # measured flux out of this side, pooled over the window
                cr = cross[:, sd, sel].sum(1)
                F, F_se = _jackknife(cr, t_occ.sum(1), lambda u, v: u / np.maximum(v, 1e-300))
                slit_rows.append((h, lo, sel.stop - 1, nl_mean, name, n_side_mean,
                                  n_est[nz], n_se[nz], T_est[nz], T_se[nz], Tz_est[nz], Tz_se[nz],
                                  F, F_se, t_occ.sum()))
        print(f"pair h = {h}: {sim.counts['pair']} collisions, "
              f"{time.perf_counter() - t_start:.1f} s", flush=True)
    head = [
        "Disc reference: two compartments (particles.Simulation, mode='two-compartment'), "
        "made by tests/validation/make_reference.py",
        f"N = {N}, W = {W}, S = 0.1, r = 0.01, e = 0.95, v_b = 0.149, g = 1, tc = 1e-5; seed "
        f"SeedSequence({c['seed']}).spawn per h; warm-up {c['t_warm']}, {BLOCKS} blocks of "
        f"{c['t_block']}",
        f"snapshots every {c['dt']} booked to N_left at that instant, pooled over windows "
        f"N_left in [lo, hi] ({WINDOW} values); nl_mean = time-weighted mean N_left; "
        "*_se: jackknife over blocks",
        "n: discs per unit area of the compartment (width W); T = (<vx^2> + <vz^2>)/2; z: disc "
        "CENTRE height (floor contact at z = r)",
    ]
    prof = _header(head) + "h,lo,hi,nl_mean,side,n_side,z_lo,z_hi,n,n_se,T,T_se\n" + "".join(
        f"{r[0]},{r[1]},{r[2]},{r[3]:.4f},{r[4]},{r[5]:.4f},{r[6]:.3f},{r[7]:.3f},"
        f"{r[8]:.6g},{r[9]:.3g},{r[10]:.6g},{r[11]:.3g}\n" for r in prof_rows)
    (HERE / "pair_profiles.csv").write_text(prof)
    slit = _header(head + ["slit strip |z - h| < S/2: n, T, Tz = <vz^2>; F: crossings out of "
                           "this side per unit time spent in the window; t_window: that time"]) \
        + "h,lo,hi,nl_mean,side,n_side,n,n_se,T,T_se,Tz,Tz_se,F,F_se,t_window\n" + "".join(
            f"{r[0]},{r[1]},{r[2]},{r[3]:.4f},{r[4]},{r[5]:.4f},{r[6]:.6g},{r[7]:.3g},{r[8]:.6g},"
            f"{r[9]:.3g},{r[10]:.6g},{r[11]:.3g},{r[12]:.6g},{r[13]:.3g},{r[14]:.1f}\n"
            for r in slit_rows)
    (HERE / "pair_slit.csv").write_text(slit)
    print(f"pair_profiles.csv, pair_slit.csv written, {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    t0 = time.perf_counter()
    if what in ("column", "all"):
        make_column()
    if what in ("knudsen", "all"):
        make_knudsen()
    if what in ("pair", "all"):
        make_pair()
    print(f"total run time {time.perf_counter() - t0:.1f} s")
