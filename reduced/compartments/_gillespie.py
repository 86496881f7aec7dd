"""Private numba kernels of the hopping chain on K compartments (``simulate.py``
validates and documents). Plain arrays in, no validation.

Channels: slit s joining compartments a = slits[s, 0] and b = slits[s, 1] carries two
channels, c = 2 s (a -> b) and c = 2 s + 1 (b -> a). The rate of channel c out of a
compartment holding n_from into one holding n_to is ``tab[row[c], n_from * m_from +
n_to * m_to]``: (m_from, m_to) = (1, 0) for fluxes of the emitter alone (one row per
distinct model, indexed by n_from), (N + 1, 1) for receiver-dependent fluxes (a row per
model over the square of pairs). Rates are in units of R_max, a power of two >= every
channel's largest rate, so each is <= 1 and time runs in units of 1/R_max (exact to
convert back).

The SSA and the first-passage lanes see the same channels by compartment: compartment
a's j-th out-channel leads to ``nbr[a, j]`` with model row ``rowk[a, j]`` (padding: the
always empty compartment K and a row of zeros), W[a] is the sum of a's out-rates, and
after a jump the compartments ``near`` the two it joined are refreshed.

Chunks, as in ``reduced.chain._gillespie``: a call advances each replica by at most about
``budget`` events and returns the number of replicas not finished; a jump drawn and not
made at a chunk's end (or at the run's end) is carried (``pending``) and made first by
the next call, so chunks change no number, and a continued run with the same model is
the one long run. Sample k of a call is taken at ``t0 + (k0 + k) dt_s``.
"""

import math

from numba import njit, prange
import numpy as np

from reduced.chain._gillespie import ssa_jump
from reduced.core._recording import SAMPLES, keep
from reduced.core._rng import poisson, uniform

CARRY = np.dtype([("t", np.float64), ("k", np.int64), ("events", np.int64), ("leaps", np.int64),
                  ("clipped", np.int64), ("block", np.int64), ("pending", np.bool_), ("t_next", np.float64),
                  ("c_next", np.int64)], align=True)


@njit(inline="always")
def _keep_sample(mode, r, k, counts, out, hist, mom, bounds, b, shift, mid):
    """Sample k of replica r: the counts (``SAMPLES``) or, reduced, the largest count."""
    if mode == SAMPLES:
        for j in range(out.shape[2]):
            out[r, k, j] = counts[j]
        return b
    m = counts[0]
    for j in range(1, counts.shape[0]):
        m = max(m, counts[j])
    return keep(mode, r, k, m, m, out, hist, mom, bounds, b, shift, mid)


@njit(cache=True)
def _samples(mode, r, k, counts, t_new, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b, shift, mid):
    """Keep the counts at every sampling time before t_new; returns (k, b). Called, not
    inlined, so that the recording's arrays stay out of the event loop."""
    ts = t0 + (k0 + k) * dt_s
    while k < n_samples and ts < t_new:
        b = _keep_sample(mode, r, k, counts, out, hist, mom, bounds, b, shift, mid)
        k += 1
        ts = t0 + (k0 + k) * dt_s
    return k, b


@njit(inline="always")
def _rate(tab, row, src, dst, m_from, m_to, cnt, c):
    return tab[row[c], cnt[src[c]] * m_from + cnt[dst[c]] * m_to]


@njit(inline="always")
def _total(rates, n):
    """The sum of rates[:n], in two interleaved partial sums (half the latency of one
    chain of additions)."""
    a = 0.0
    b = 0.0
    m = n - n % 2
    for j in range(0, m, 2):
        a += rates[j]
        b += rates[j + 1]
    if m < n:
        a += rates[m]
    return a + b


@njit(inline="always")
def _refresh(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt, q):
    """Compartment q's total out-rate W[q] and, unless one emitter-only model serves
    every slit (``one``: then W[q] = deg[q] F(N_q) and the channels are equal), its
    out-channel rates cw[q], summed in the order :func:`_pick` accumulates them (the
    two agree to the last bit)."""
    if one:
        W[q] = deg[q] * tab[0, cnt[q]]
        return
    n = cnt[q] * m_from
    s = 0.0
    for j in range(nbr.shape[1]):
        x = tab[rowk[q, j], n + cnt[nbr[q, j]] * m_to]
        cw[q, j] = x
        s += x
    W[q] = s


@njit(inline="always")
def _jump(W, cw, tab, rowk, nbr, near, deg, one, m_from, m_to, cnt, a, j):
    """Move one disc from a to its j-th neighbour and refresh the compartments whose
    rates that changed (``near``: a compartment and, for receiver-dependent fluxes, the
    compartments emitting into it). Returns the receiver."""
    b = nbr[a, j]
    cnt[a] -= 1
    cnt[b] += 1
    for e in range(near.shape[1]):
        _refresh(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt, near[a, e])
        _refresh(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt, near[b, e])
    return b


@njit(inline="always")
def _pick(W, cw, tab, deg, one, cnt, K, x):
    """The channel at x in [0, R): the compartment a whose cumulative weight passes x,
    then its out-channel j; returns (a, j, v) with v in (0, 1] the position of x within
    the channel (uniform given the channel), or a = -1 where rounding put x past the
    last channel. The searches are branch-free (the choice is a coin flip the branch
    predictor loses); with ``one`` model the (at most two) channels of a are equal, so
    one compare gives j, and the division that gives v is off the chain of dependent
    operations from one event to the next."""
    a = 0
    below = 0.0
    acc = 0.0
    for q in range(K):
        acc += W[q]
        low = acc <= x
        a += low
        below = acc if low else below
    if a >= K:
        return -1, 0, 1.0
    y = x - below
    if one:  # at most two equal channels (row, ring): a compare, no division, picks one
        fa = tab[0, cnt[a]]
        j = min(int(y >= fa), deg[a] - 1)
        return a, j, min(max((y - j * fa) / fa, 5e-324), 1.0)
    j = 0
    below = 0.0
    acc = 0.0
    for i in range(cw.shape[1]):
        acc += cw[a, i]
        low = acc <= y
        j += low
        below = acc if low else below
    if j >= cw.shape[1]:
        return -1, 0, 1.0
    return a, j, min(max((y - below) / cw[a, j], 5e-324), 1.0)


@njit(inline="always")
def _weights(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt):
    for q in range(W.shape[0]):
        _refresh(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt, q)


@njit(cache=True, parallel=True)
def ssa(carry, counts, state, tab, rowk, nbr, near, deg, one, m_from, m_to, t0, k0, dt_s, n_samples, budget,
        mode, out, hist, mom, bounds, shift, mid):
    """Direct-method SSA on the compositions, one uniform per event: u R (R the total
    rate) picks a compartment by its total out-rate W_a and then one of its slits
    (:func:`_pick`), and u rescaled within the chosen channel (uniform again,
    conditionally) gives the holding time -log(u') / R. After a jump only the
    compartments whose rates it changed are looked up again (two for emitter-only
    fluxes); R is re-summed from the K weights (not updated by differences, which would
    lose the small rates of a clustered state to cancellation). A pending jump is
    stored as c_next = a D + j (D the widest neighbour list)."""
    left = 0
    K = nbr.shape[0] - 1  # without the padding compartment
    D = nbr.shape[1]
    for r in prange(carry.shape[0]):
        cr = carry[r]
        k = cr.k
        if k >= n_samples:
            continue
        t, ev, b = cr.t, cr.events, cr.block
        cnt = counts[r]
        W = np.empty(K + 1)
        cw = np.empty((K + 1, D))
        _weights(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt)
        s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
        if cr.pending:  # the jump the last call drew and did not make, after the samples before it
            k, b = _samples(mode, r, k, cnt, cr.t_next, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                            shift, mid)
            if k >= n_samples:
                cr.k, cr.block = k, b
                continue
            t = cr.t_next
            _jump(W, cw, tab, rowk, nbr, near, deg, one, m_from, m_to, cnt, cr.c_next // D, cr.c_next % D)
            ev += 1
            cr.pending = False
        ts = t0 + (k0 + k) * dt_s
        ev_stop = ev + budget
        span = budget / (K * D)  # at most ~budget events in this much kernel time (each rate <= 1)
        t_check = t + span
        tb = min(ts, t_check)
        while True:
            total = _total(W, K)
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            a, j, v = _pick(W, cw, tab, deg, one, cnt, K, u * total)
            if a < 0:  # x rounded up to R (or R = 0: no jump is ever made)
                if total > 0.0:
                    continue
                t_new = math.inf
                a = 0
            else:
                t_new = t - math.log(v) / total
            if t_new > tb:  # past a sampling time or a budget check: rare
                if ts < t_new:
                    k, b = _samples(mode, r, k, cnt, t_new, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                                    shift, mid)
                    ts = t0 + (k0 + k) * dt_s
                if k >= n_samples:
                    cr.pending, cr.t_next, cr.c_next = True, t_new, a * D + j
                    break
                if t_new > t_check:
                    if ev >= ev_stop:
                        cr.pending, cr.t_next, cr.c_next = True, t_new, a * D + j
                        break
                    t_check = t_new + span
                tb = min(ts, t_check)
            t = t_new
            _jump(W, cw, tab, rowk, nbr, near, deg, one, m_from, m_to, cnt, a, j)
            ev += 1
        cr.t, cr.k, cr.events, cr.block = t, k, ev, b
        state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
        if k < n_samples:
            left += 1
    return left


@njit(cache=True, parallel=True)
def ssa_two(carry, counts, state, p_up, inv_up, inv_dn, hold, t0, k0, dt_s, n_samples, budget,
            mode, out, hist, mom, bounds, shift, mid):
    """K = 2 in a row: the two-compartment chain's own step (``reduced.chain._gillespie.ssa_jump``
    on the tables of ``reduced.chain.gillespie.chain_tables``, n = counts[0] = n_left), so the
    random stream is consumed as ``reduced.chain.gillespie.simulate`` consumes it and a fresh
    run gives its trajectories exactly. Channel 1 (compartment 1 -> 0) is "up"."""
    left = 0
    for r in prange(carry.shape[0]):
        cr = carry[r]
        k = cr.k
        if k >= n_samples:
            continue
        t, ev, b = cr.t, cr.events, cr.block
        cnt = counts[r]
        n = cnt[0]
        s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
        if cr.pending:
            k, b = _samples(mode, r, k, cnt, cr.t_next, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                            shift, mid)
            if k >= n_samples:
                cr.k, cr.block = k, b
                continue
            t = cr.t_next
            n += 2 * cr.c_next - 1
            ev += 1
            cr.pending = False
        cnt[0], cnt[1] = n, cnt[0] + cnt[1] - n
        ts = t0 + (k0 + k) * dt_s
        ev_stop = ev + budget
        t_check = t + budget
        tb = min(ts, t_check)
        while True:
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            t_new, up = ssa_jump(u, t, p_up[n], inv_up[n], inv_dn[n], hold[n])
            if t_new > tb:
                if ts < t_new:
                    tot = cnt[0] + cnt[1]
                    cnt[0], cnt[1] = n, tot - n
                    k, b = _samples(mode, r, k, cnt, t_new, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                                    shift, mid)
                    ts = t0 + (k0 + k) * dt_s
                if k >= n_samples:
                    cr.pending, cr.t_next, cr.c_next = True, t_new, up
                    break
                if t_new > t_check:
                    if ev >= ev_stop:
                        cr.pending, cr.t_next, cr.c_next = True, t_new, up
                        break
                    t_check = t_new + budget
                tb = min(ts, t_check)
            t = t_new
            n += 2 * up - 1
            ev += 1
        tot = cnt[0] + cnt[1]
        cnt[0], cnt[1] = n, tot - n
        cr.t, cr.k, cr.events, cr.block = t, k, ev, b
        state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
        if k < n_samples:
            left += 1
    return left


# a lane's current trial for the first-passage kernels: its index, elapsed time (kernel
# units), order parameter j = sum_k w_k N_k and its running maximum, events so far
TRIAL_CARRY = np.dtype([("i", np.int64), ("t", np.float64), ("j", np.int64), ("top", np.int64),
                        ("events", np.int64)], align=True)


@njit(cache=True)
def _lane(L, start, lanes, carry, cur, tab, rowk, nbr, near, deg, one, m_from, m_to, w, lo, hi, max_events, budget,
          c_out, t_out, code_out, max_out, ev_out):
    """The trials of lane L (trials L, L + n_lanes, ...), exact SSA as :func:`ssa`, at
    most ``budget`` events: a trial ends when j >= hi (code 1) or j <= lo (code 0),
    checked before every jump, or at ``max_events`` (code -1). ``cur[L]`` holds the
    current trial's counts (with the padding compartment). Returns 1 if trials are left."""
    n_lanes = lanes.shape[0]
    m = start.shape[0]
    K = nbr.shape[0] - 1
    cr = carry[L]
    i, t, j, top, ev = cr.i, cr.t, cr.j, cr.top, cr.events
    if i >= m:
        return 0
    cnt = cur[L]
    W = np.empty(K + 1)
    cw = np.empty((K + 1, nbr.shape[1]))
    _weights(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt)
    s0, s1, s2, s3 = lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3]
    todo = budget
    while i < m:
        code = -1
        paused = False
        while True:
            if j >= hi:
                code = 1
                break
            if j <= lo:
                code = 0
                break
            if ev >= max_events:
                break
            if todo == 0:
                paused = True
                break
            todo -= 1
            total = _total(W, K)
            if not total > 0.0:  # nothing can move: the trial is stuck for ever
                ev = max_events
                break
            u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
            a, q, v = _pick(W, cw, tab, deg, one, cnt, K, u * total)
            if a < 0:
                continue
            t -= math.log(v) / total
            b2 = _jump(W, cw, tab, rowk, nbr, near, deg, one, m_from, m_to, cnt, a, q)
            j += w[b2] - w[a]
            ev += 1
            if j > top:
                top = j
        if paused:
            break
        for k in range(cnt.shape[0]):
            c_out[i, k] = cnt[k]
        t_out[i] = t
        code_out[i] = code
        max_out[i] = top
        ev_out[i] = ev
        i += n_lanes
        if i < m:
            j = 0
            for k in range(cnt.shape[0]):
                cnt[k] = start[i, k]
                j += w[k] * cnt[k]
            _weights(W, cw, tab, rowk, nbr, deg, one, m_from, m_to, cnt)
            t = 0.0
            top = j
            ev = 0
    cr.i, cr.t, cr.j, cr.top, cr.events = i, t, j, top, ev
    lanes[L, 0], lanes[L, 1], lanes[L, 2], lanes[L, 3] = s0, s1, s2, s3
    return 1 if i < m else 0


@njit(cache=True)
def trials(start, lanes, carry, cur, tab, rowk, nbr, near, deg, one, m_from, m_to, w, lo, hi, max_events, budget,
           c_out, t_out, code_out, max_out, ev_out):
    """All lanes in this thread (small batches)."""
    left = 0
    for L in range(lanes.shape[0]):
        left += _lane(L, start, lanes, carry, cur, tab, rowk, nbr, near, deg, one, m_from, m_to, w, lo, hi, max_events,
                      budget, c_out, t_out, code_out, max_out, ev_out)
    return left


@njit(cache=True, parallel=True)
def trials_parallel(start, lanes, carry, cur, tab, rowk, nbr, near, deg, one, m_from, m_to, w, lo, hi, max_events,
                    budget, c_out, t_out, code_out, max_out, ev_out):
    """Lanes over the numba threads; the same numbers as :func:`trials`."""
    left = 0
    for L in prange(lanes.shape[0]):
        left += _lane(L, start, lanes, carry, cur, tab, rowk, nbr, near, deg, one, m_from, m_to, w, lo, hi, max_events,
                      budget, c_out, t_out, code_out, max_out, ev_out)
    return left


EXACT_BELOW = 10.0  # tau-leaping takes single SSA steps where a leap would hold fewer events


@njit(inline="always")
def _leap_length(rates, tab, row, src, dst, m_from, m_to, cnt, n_ch, K, N, tau_error):
    """The leap length at the current state (kernel time), the rule of
    ``reduced.chain.gillespie.leap_lengths`` per compartment: the expected change and the
    standard deviation of every N_q in a leap at most max(tau_error N_q / 2, 1) (Cao,
    Gillespie & Petzold 2006, g = 2 since F grows like n^2 at small n), and the leap at
    most tau_error / lambda, lambda = max_q sum over the channels touching q of |dF/dn|
    (a Gershgorin bound on the drift's Jacobian: a leap shorter than every local
    relaxation time, so the scheme is a stable Euler-like step)."""
    tau = math.inf
    lam = 0.0
    for q in range(K):
        mu = 0.0
        sig2 = 0.0
        g = 0.0
        for c in range(n_ch):
            if src[c] == q or dst[c] == q:
                r = rates[c]
                if src[c] == q:
                    mu -= r
                else:
                    mu += r
                sig2 += r
                a = cnt[src[c]]
                b = cnt[dst[c]]
                if a < N:  # |dF/dn| of the channel's emitter (and receiver, for pair fluxes)
                    g += abs(tab[row[c], (a + 1) * m_from + b * m_to] - r)
                if m_to != 0 and b < N:
                    g += abs(tab[row[c], a * m_from + (b + 1) * m_to] - r)
        lam = max(lam, g)
        lim = max(tau_error * cnt[q] / 2.0, 1.0)
        if mu != 0.0:
            tau = min(tau, lim / abs(mu))
        if sig2 > 0.0:
            tau = min(tau, lim * lim / sig2)
    if lam > 0.0:
        tau = min(tau, tau_error / lam)
    return tau


@njit(cache=True, parallel=True)
def tau_leap(carry, counts, state, tab, row, src, dst, m_from, m_to, tau_error, t0, k0, dt_s, n_samples, budget,
             mode, out, hist, mom, bounds, shift, mid):
    """Poisson tau-leaping on the compositions, at most ``budget`` leaps or exact steps
    per replica and call. Each leap of length h (:func:`_leap_length`, shortened to end
    on the next sampling time, so samples are the state at their time exactly) draws a
    Poisson(rate_c h) number of jumps for every channel c. A compartment left below 0 is
    clipped: the jumps out of it are undone (from its first channels on) until it holds
    0, which keeps sum N; such a leap counts in ``clipped``. Where a leap would hold
    fewer than EXACT_BELOW events the kernel takes one exact SSA step instead (channel
    and holding time from two uniforms); a step drawn past the run's end is carried
    (``pending``) and made first by the next call, as in :func:`ssa`."""
    left = 0
    n_ch = src.shape[0] - 1
    for r in prange(carry.shape[0]):
        cr = carry[r]
        k = cr.k
        if k >= n_samples:
            continue
        t, ev, b, n_leaps, n_clip = cr.t, cr.events, cr.block, cr.leaps, cr.clipped
        cnt = counts[r]
        K = cnt.shape[0] - 1
        N = 0
        for q in range(K):
            N += cnt[q]
        rates = np.empty(n_ch + 1)
        jumps = np.empty(n_ch, np.int64)
        s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
        if cr.pending:
            k, b = _samples(mode, r, k, cnt, cr.t_next, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                            shift, mid)
            if k >= n_samples:
                cr.k, cr.block = k, b
                continue
            c = cr.c_next
            t = cr.t_next
            cnt[src[c]] -= 1
            cnt[dst[c]] += 1
            ev += 1
            cr.pending = False
        todo = budget
        while k < n_samples and todo > 0:
            todo -= 1
            ts = t0 + (k0 + k) * dt_s
            if ts <= t:  # a sample due now (the start of a fresh run)
                b = _keep_sample(mode, r, k, cnt, out, hist, mom, bounds, b, shift, mid)
                k += 1
                continue
            for c in range(n_ch + 1):
                rates[c] = _rate(tab, row, src, dst, m_from, m_to, cnt, c)
            total = _total(rates, n_ch)
            tau = _leap_length(rates, tab, row, src, dst, m_from, m_to, cnt, n_ch, K, N, tau_error)
            if not tau * total >= EXACT_BELOW:
                u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                v, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
                x = u * total
                c = 0
                acc = 0.0
                for j in range(n_ch):
                    acc += rates[j]
                    c += acc <= x
                if c >= n_ch:
                    if total > 0.0:
                        continue
                    t_new = math.inf
                    c = 0
                else:
                    t_new = t - math.log(v) / total
                k, b = _samples(mode, r, k, cnt, t_new, t0, k0, dt_s, n_samples, out, hist, mom, bounds, b,
                                shift, mid)
                if k >= n_samples:
                    cr.pending, cr.t_next, cr.c_next = True, t_new, c
                    break
                cnt[src[c]] -= 1
                cnt[dst[c]] += 1
                ev += 1
                t = t_new
                continue
            h = tau
            land = False
            if t + h >= ts:
                h = ts - t
                land = True
            for c in range(n_ch):
                jumps[c], s0, s1, s2, s3 = poisson(rates[c] * h, s0, s1, s2, s3)
                cnt[src[c]] -= jumps[c]
                cnt[dst[c]] += jumps[c]
            clipped = False
            again = True
            while again:  # undo jumps out of compartments left below 0
                again = False
                for q in range(K):
                    if cnt[q] < 0:
                        clipped = True
                        for c in range(n_ch):
                            if src[c] == q and jumps[c] > 0 and cnt[q] < 0:
                                u_ = min(jumps[c], -cnt[q])
                                jumps[c] -= u_
                                cnt[q] += u_
                                cnt[dst[c]] -= u_
                                if cnt[dst[c]] < 0:
                                    again = True
            for c in range(n_ch):
                ev += jumps[c]
            n_leaps += 1
            n_clip += clipped
            if land:
                t = ts
                b = _keep_sample(mode, r, k, cnt, out, hist, mom, bounds, b, shift, mid)
                k += 1
            else:
                t += h
        cr.t, cr.k, cr.events, cr.block, cr.leaps, cr.clipped = t, k, ev, b, n_leaps, n_clip
        state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
        if k < n_samples:
            left += 1
    return left
