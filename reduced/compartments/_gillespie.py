"""Private numba kernels of the hopping chain on K compartments (``gillespie.py``
validates, documents and builds the bundles). Plain arrays and bundles in, no
validation.

Channels: slit s joining compartments a = slits[s, 0] and b = slits[s, 1] carries two
channels, c = 2 s (a -> b) and c = 2 s + 1 (b -> a). The rate of channel c out of a
compartment holding n_from into one holding n_to is ``tab[row[c], n_from * m_from +
n_to * m_to]``: (m_from, m_to) = (1, 0) for fluxes of the emitter alone (one row per
distinct model, indexed by n_from), (N + 1, 1) for receiver-dependent fluxes (a row per
model over the square of pairs). Rates are in units of R_max, a power of two >= every
channel's largest rate, so each is <= 1 and time runs in units of 1/R_max (exact to
convert back). The tables travel as one :data:`Rates`.

The SSA and the first-passage lanes see the same channels by compartment: compartment
a's j-th out-channel leads to ``nbr[a, j]`` with model row ``rowk[a, j]`` (padding: the
always empty compartment K and a row of zeros), W[a] is the sum of a's out-rates, and
after a jump the compartments ``near`` the two it joined are refreshed.

The SSA is the direct method's event loop of ``reduced.chain._gillespie``
(``direct_chunk``: chunks of about ``budget`` events per replica and call, the jump drawn
and not made at a chunk's end or at the run's end carried (``pending``) and made first by
the next call, so chunks change no number, and a continued run with the same model is
the one long run) with this chain's draw, jump and samples plugged in; for K = 2 in a
row with the two-compartment chain's own draw (:func:`ssa_two`). The first-passage
lanes are the splitting estimator's lane loop (``reduced.rare._trials.lane``) with this
chain's step. Sample k of a call is taken at ``t0 + (k0 + k) dt_s`` (the ``Clock``).
"""

from collections import namedtuple
import math

from numba import njit, prange
import numpy as np

from reduced.chain._gillespie import Chain, direct_chunk, draw, resume, sample_time
from reduced.core._recording import SAMPLES, tally
from reduced.core._rng import poisson, uniform
from reduced.rare._trials import LANE_INT, lane, parallel, serial

CARRY = np.dtype([("t", np.float64), ("k", np.int64), ("events", np.int64), ("leaps", np.int64),
                  ("clipped", np.int64), ("block", np.int64), ("pending", np.bool_), ("t_next", np.float64),
                  ("c_next", np.int64)], align=True)
TRIAL_CARRY = LANE_INT  # a lane's current trial: y = j = sum_k w_k N_k, the order parameter

Rates = namedtuple("Rates", "tab row src dst rowk nbr near deg one m_from m_to")
"""The rate tables and the channels: by channel (``row``, ``src``, ``dst``: tau-leaping)
and by compartment (``rowk``, ``nbr``, ``near``, ``deg``: the SSA); ``one``: a single
emitter-only model serves every slit of a row or ring."""
Scratch = namedtuple("Scratch", "W cw")
"""Per replica (or lane) r: the compartments' total out-rates W[r] (K + 1) and their
out-channels' rates cw[r] (K + 1, D), recomputed from the counts at every call: the
kernels allocate nothing, so they compile without reference counting."""
Trial = namedtuple("Trial", Rates._fields + ("w", "cur") + Scratch._fields)
"""The first-passage lanes' dynamics: the fields of :data:`Rates` (so it serves where
they are read), the weights w of the order parameter j = sum_k w_k N_k, each lane's
current counts ``cur[L]`` and its :data:`Scratch` rows. Flat, not a Rates inside: numba
0.68's parallel loop takes a tuple of arrays read from inside a bundle for an array and
fails to compile."""


@njit(inline="always")
def _keep_sample(mode, r, k, counts, rec, b):
    """Sample k of replica r: the counts (``SAMPLES``) or, reduced, the largest count."""
    if mode == SAMPLES:
        for j in range(rec.out.shape[2]):
            rec.out[r, k, j] = counts[j]
        return b
    m = counts[0]
    for j in range(1, counts.shape[0]):
        m = max(m, counts[j])
    return tally(r, k, m, m, rec, b)


@njit(cache=True)
def samples(mode, r, k, counts, t_new, clock, rec, b):
    """Keep the counts at every sampling time before t_new; returns (k, b). Called, not
    inlined, so that the recording's arrays stay out of the event loop."""
    ts = sample_time(clock, k)
    while k < clock.n_samples and ts < t_new:
        b = _keep_sample(mode, r, k, counts, rec, b)
        k += 1
        ts = sample_time(clock, k)
    return k, b


@njit(inline="always")
def _rate(rt, cnt, c):
    return rt.tab[rt.row[c], cnt[rt.src[c]] * rt.m_from + cnt[rt.dst[c]] * rt.m_to]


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
def _refresh(W, cw, rt, cnt, q):
    """Compartment q's total out-rate W[q] and, unless one emitter-only model serves
    every slit (``one``: then W[q] = deg[q] F(N_q) and the channels are equal), its
    out-channel rates cw[q], summed in the order :func:`_pick` accumulates them (the
    two agree to the last bit)."""
    if rt.one:
        W[q] = rt.deg[q] * rt.tab[0, cnt[q]]
        return
    n = cnt[q] * rt.m_from
    s = 0.0
    for j in range(rt.nbr.shape[1]):
        x = rt.tab[rt.rowk[q, j], n + cnt[rt.nbr[q, j]] * rt.m_to]
        cw[q, j] = x
        s += x
    W[q] = s


@njit(inline="always")
def _jump(W, cw, rt, cnt, a, j):
    """Move one disc from a to its j-th neighbour and refresh the compartments whose
    rates that changed (``near``: a compartment and, for receiver-dependent fluxes, the
    compartments emitting into it). Returns the receiver."""
    b = rt.nbr[a, j]
    cnt[a] -= 1
    cnt[b] += 1
    for e in range(rt.near.shape[1]):
        _refresh(W, cw, rt, cnt, rt.near[a, e])
        _refresh(W, cw, rt, cnt, rt.near[b, e])
    return b


@njit(inline="always")
def _pick(W, cw, rt, cnt, K, x):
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
    if rt.one:  # at most two equal channels (row, ring): a compare, no division, picks one
        fa = rt.tab[0, cnt[a]]
        j = min(int(y >= fa), rt.deg[a] - 1)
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
def _weights(W, cw, rt, cnt):
    for q in range(W.shape[0]):
        _refresh(W, cw, rt, cnt, q)


# -- the direct method on the compositions: x = (counts, W, cw) ------------------------
@njit(inline="always")
def _draw(rt, x, t, rng):
    """The next jump, one uniform: u R (R the total rate) picks a compartment by its
    total out-rate W_a and then one of its slits (:func:`_pick`), and u rescaled within
    the chosen channel (uniform again, conditionally) gives the holding time -log(u') /
    R. R is re-summed from the K weights (not updated by differences, which would lose
    the small rates of a clustered state to cancellation). Returns (time, (a, j), rng);
    time inf where R = 0 (no jump is ever made)."""
    cnt, W, cw = x
    K = W.shape[0] - 1
    s0, s1, s2, s3 = rng
    total = _total(W, K)
    u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
    a, j, v = _pick(W, cw, rt, cnt, K, u * total)
    if a < 0:  # rare: out of line, so that the event loop holds no loop of its own (~9 %)
        t_new, a, j, s0, s1, s2, s3 = _redraw(rt, cnt, W, cw, t, total, s0, s1, s2, s3)
        return t_new, (a, j), (s0, s1, s2, s3)
    return t - math.log(v) / total, (a, j), (s0, s1, s2, s3)


@njit(cache=True, _nrt=False)
def _redraw(rt, cnt, W, cw, t, total, s0, s1, s2, s3):
    """:func:`_draw` after a draw that rounding put past the last channel: time inf if R =
    0 (no jump is ever made), else drawn again until a channel is hit."""
    K = W.shape[0] - 1
    while total > 0.0:
        total = _total(W, K)
        u, s0, s1, s2, s3 = uniform(s0, s1, s2, s3)
        a, j, v = _pick(W, cw, rt, cnt, K, u * total)
        if a >= 0:
            return t - math.log(v) / total, a, j, s0, s1, s2, s3
    return math.inf, 0, 0, s0, s1, s2, s3


@njit(inline="always")
def _make(rt, x, move, t, r):
    """The jump made; only the compartments whose rates it changed are looked up again
    (two for emitter-only fluxes)."""
    _jump(x[1], x[2], rt, x[0], move[0], move[1])
    return x


@njit(inline="always")
def _until(mode, r, k, ts, x, t_new, dyn, clock, rec, b):
    return _until_counts(mode, r, k, ts, x[0], t_new, dyn, clock, rec, b)


@njit(inline="always")
def _until_counts(mode, r, k, ts, cnt, t_new, dyn, clock, rec, b):
    """The counts at every sampling time before t_new, by :func:`samples` (called, not
    inlined)."""
    if ts < t_new:
        k, b = samples(mode, r, k, cnt, t_new, clock, rec, b)
        ts = sample_time(clock, k)
    return k, ts, b


@njit(cache=True, parallel=True)
def ssa(carry, counts, state, rates, clock, rec, scratch):
    """Direct-method SSA on the compositions, one uniform per event (:func:`_draw`),
    about ``clock.budget`` events per replica and call. A pending jump is stored as
    c_next = a D + j (D the widest neighbour list)."""
    left = 0
    for r in prange(carry.shape[0]):
        left += _ssa_chunk(r, carry, counts, state, rates, clock, rec, scratch)
    return left


@njit(cache=True, _nrt=False)
def _ssa_chunk(r, carry, counts, state, rates, clock, rec, scratch):
    """One replica's chunk of :func:`ssa`; returns 1 if it is not finished."""
    c = carry[r]
    if c.k >= clock.n_samples:
        return 0
    cnt, W, cw = counts[r], scratch.W[r], scratch.cw[r]
    _weights(W, cw, rates, cnt)
    D = rates.nbr.shape[1]
    rng = (state[r, 0], state[r, 1], state[r, 2], state[r, 3])
    held = (c.c_next // D, c.c_next % D)
    _, held, rng = direct_chunk(r, rec.mode, c, (cnt, W, cw), held, rng, rates, clock, rec, _draw, _make, _until)
    c.c_next = held[0] * D + held[1]
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = rng
    return 1 if c.k < clock.n_samples else 0


# -- K = 2 in a row: the two-compartment chain, x = (n, counts) ------------------------
@njit(inline="always")
def _two_make(dyn, x, up, t, r):
    return x[0] + 2 * up - 1, x[1]


@njit(inline="always")
def _two_until(mode, r, k, ts, x, t_new, dyn, clock, rec, b):
    """The counts (n, N - n) at every sampling time before t_new."""
    n, cnt = x
    tot = cnt[0] + cnt[1]
    cnt[0], cnt[1] = n, tot - n
    return _until_counts(mode, r, k, ts, cnt, t_new, dyn, clock, rec, b)


@njit(cache=True, parallel=True)
def ssa_two(carry, counts, state, tabs, clock, rec):
    """K = 2 in a row: the two-compartment chain's own draw (``reduced.chain._gillespie.draw``
    on the tables of ``reduced.chain.gillespie.chain_tables``, n = counts[0] = n_left), so
    the random stream is consumed as ``reduced.chain.gillespie.simulate`` consumes it and a
    fresh run gives its trajectories exactly. Channel 1 (compartment 1 -> 0) is "up"."""
    left = 0
    for r in prange(carry.shape[0]):
        left += _two_chunk(r, carry, counts, state, tabs, clock, rec)
    return left


@njit(cache=True, _nrt=False)
def _two_chunk(r, carry, counts, state, tabs, clock, rec):
    """One replica's chunk of :func:`ssa_two`; returns 1 if it is not finished."""
    c = carry[r]
    if c.k >= clock.n_samples:
        return 0
    cnt = counts[r]
    rng = (state[r, 0], state[r, 1], state[r, 2], state[r, 3])
    x, up, rng = direct_chunk(r, rec.mode, c, (cnt[0], cnt), c.c_next, rng, Chain(tabs, None), clock, rec, draw,
                              _two_make, _two_until)
    tot = cnt[0] + cnt[1]
    cnt[0], cnt[1] = x[0], tot - x[0]
    c.c_next = up
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = rng
    return 1 if c.k < clock.n_samples else 0


# -- first-passage lanes: y = j, x = (counts, W, cw) ------------------------------------
@njit(inline="always")
def _lane_context(dyn, L):
    cnt, W, cw = dyn.cur[L], dyn.W[L], dyn.cw[L]
    _weights(W, cw, dyn, cnt)
    return cnt, W, cw


@njit(inline="always")
def _lane_begin(dyn, start, i, x):
    cnt, W, cw = x
    j = 0
    for k in range(cnt.shape[0]):
        cnt[k] = start[i, k]
        j += dyn.w[k] * cnt[k]
    _weights(W, cw, dyn, cnt)
    return j


@njit(inline="always")
def _lane_advance(dyn, j, x, t, ev, cap, rng):
    """One jump of the SSA as :func:`_draw` (a draw that rounding put past the last
    channel is drawn again at the next step)."""
    cnt, W, cw = x
    K = W.shape[0] - 1
    total = _total(W, K)
    if not total > 0.0:  # nothing can move: the trial is stuck for ever
        return j, t, cap, rng
    u, s0, s1, s2, s3 = uniform(rng[0], rng[1], rng[2], rng[3])
    a, q, v = _pick(W, cw, dyn, cnt, K, u * total)
    if a < 0:
        return j, t, ev, (s0, s1, s2, s3)
    t -= math.log(v) / total
    b = _jump(W, cw, dyn, cnt, a, q)
    return j + dyn.w[b] - dyn.w[a], t, ev + 1, (s0, s1, s2, s3)


@njit(inline="always")
def _lane_put(dyn, out, i, j, x, t, ev):
    cnt = x[0]
    for k in range(cnt.shape[0]):
        out.state[i, k] = cnt[k]
    out.t[i] = t


@njit(cache=True, _nrt=False)
def _lane(L, batch, trial, out):
    return lane(L, batch, trial, out, _lane_context, _lane_begin, _lane_advance, _lane_put)


@njit(cache=True)
def trials(batch, trial, out):
    """The trials of a batch (``reduced.rare._trials.Batch``; ``trial`` a :data:`Trial`),
    exact SSA as :func:`ssa`, all lanes in this thread: a trial ends when j >= hi (code 1)
    or j <= lo (code 0), checked before every jump, or at the cap (code -1)."""
    return serial(batch, trial, out, _lane)


@njit(cache=True, parallel=True)
def trials_parallel(batch, trial, out):
    """:func:`trials` with the lanes over the numba threads (the same numbers)."""
    return parallel(batch, trial, out, _lane)


EXACT_BELOW = 10.0  # tau-leaping takes single SSA steps where a leap would hold fewer events


@njit(inline="always")
def _leap_length(rates, rt, cnt, n_ch, K, N, tau_error):
    """The leap length at the current state (kernel time), the rule of
    ``reduced.chain.gillespie.leap_lengths`` per compartment: the expected change and the
    standard deviation of every N_q in a leap at most max(tau_error N_q / 2, 1) (Cao,
    Gillespie & Petzold 2006, g = 2 since F grows like n^2 at small n), and the leap at
    most tau_error / lambda, lambda = max_q sum over the channels touching q of |dF/dn|
    (a Gershgorin bound on the drift's Jacobian: a leap shorter than every local
    relaxation time, so the scheme is a stable Euler-like step)."""
    tab, row, src, dst, m_from, m_to = rt.tab, rt.row, rt.src, rt.dst, rt.m_from, rt.m_to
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
def tau_leap(carry, counts, state, rates, tau_error, clock, rec):
    """Poisson tau-leaping on the compositions, at most ``budget`` leaps or exact steps
    per replica and call. Each leap of length h (:func:`_leap_length`, shortened to end
    on the next sampling time, so samples are the state at their time exactly) draws a
    Poisson(rate_c h) number of jumps for every channel c (:func:`_leap`). Where a leap
    would hold fewer than EXACT_BELOW events the kernel takes one exact SSA step instead
    (:func:`_exact_step`); a step drawn past the run's end is carried (``pending``) and
    made first by the next call (``reduced.chain._gillespie.resume``), as in :func:`ssa`."""
    left = 0
    for r in prange(carry.shape[0]):
        left += _tau_chunk(r, carry, counts, state, rates, tau_error, clock, rec)
    return left


@njit(cache=True)
def _tau_chunk(r, carry, counts, state, rates, tau_error, clock, rec):
    """One replica's chunk of :func:`tau_leap`; returns 1 if it is not finished. A
    function of its own, not inlined into the prange loop: numba 0.68 lost the first
    sample's writes to ``rec.out`` there."""
    c = carry[r]
    n_samples, mode = clock.n_samples, rec.mode
    if c.k >= n_samples:
        return 0
    cnt = counts[r]
    K = cnt.shape[0] - 1
    N = 0
    for q in range(K):
        N += cnt[q]
    n_ch = rates.src.shape[0] - 1
    chan = np.empty(n_ch + 1)  # the channels' rates now
    jumps = np.empty(n_ch, np.int64)
    s0, s1, s2, s3 = state[r, 0], state[r, 1], state[r, 2], state[r, 3]
    _, t, k, ev, b, done = resume(r, mode, c, cnt, c.c_next, rates, clock, rec, _make_channel, _until_counts)
    if done:
        c.k, c.block = k, b
        return 0
    n_leaps, n_clip = c.leaps, c.clipped
    todo = clock.budget
    while k < n_samples and todo > 0:
        todo -= 1
        ts = sample_time(clock, k)
        if ts <= t:  # a sample due now (the start of a fresh run)
            b = _keep_sample(mode, r, k, cnt, rec, b)
            k += 1
            continue
        for ch in range(n_ch + 1):
            chan[ch] = _rate(rates, cnt, ch)
        total = _total(chan, n_ch)
        tau = _leap_length(chan, rates, cnt, n_ch, K, N, tau_error)
        if not tau * total >= EXACT_BELOW:
            t_new, ch, s0, s1, s2, s3 = _exact_step(chan, total, n_ch, t, s0, s1, s2, s3)
            if ch < 0:  # x rounded up to R: draw again
                continue
            k, b = samples(mode, r, k, cnt, t_new, clock, rec, b)
            if k >= n_samples:
                c.pending, c.t_next, c.c_next = True, t_new, ch
                break
            _make_channel(rates, cnt, ch, t_new, r)
            ev += 1
            t = t_new
            continue
        h = tau
        land = False
        if t + h >= ts:
            h = ts - t
            land = True
        made, clipped, s0, s1, s2, s3 = _leap(chan, rates, cnt, jumps, h, s0, s1, s2, s3)
        ev += made
        n_leaps += 1
        n_clip += clipped
        if land:
            t = ts
            b = _keep_sample(mode, r, k, cnt, rec, b)
            k += 1
        else:
            t += h
    c.t, c.k, c.events, c.block, c.leaps, c.clipped = t, k, ev, b, n_leaps, n_clip
    state[r, 0], state[r, 1], state[r, 2], state[r, 3] = s0, s1, s2, s3
    return 1 if k < n_samples else 0


@njit(inline="always")
def _make_channel(rt, cnt, ch, t, r):
    """One jump through channel ch."""
    cnt[rt.src[ch]] -= 1
    cnt[rt.dst[ch]] += 1
    return cnt


@njit(inline="always")
def _exact_step(rates, total, n_ch, t, s0, s1, s2, s3):
    """One exact SSA step, channel and holding time from two uniforms: (time, channel,
    generator state); channel -1 where rounding put the draw past the last channel (draw
    again), time inf where the total rate is 0. (The generator state goes in and out as
    scalars here: as a tuple it broke numba 0.68's array analysis of the prange loop.)"""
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
            return 0.0, -1, s0, s1, s2, s3
        return math.inf, 0, s0, s1, s2, s3
    return t - math.log(v) / total, c, s0, s1, s2, s3


@njit(inline="always")
def _leap(rates, rt, cnt, jumps, h, s0, s1, s2, s3):
    """One leap of length h: Poisson(rate_c h) jumps through every channel c, then
    :func:`_clip`. Returns (jumps made, whether the leap was clipped, generator state)."""
    n_ch = jumps.shape[0]
    for c in range(n_ch):
        jumps[c], s0, s1, s2, s3 = poisson(rates[c] * h, s0, s1, s2, s3)
        cnt[rt.src[c]] -= jumps[c]
        cnt[rt.dst[c]] += jumps[c]
    clipped = _clip(rt, cnt, jumps)
    made = 0
    for c in range(n_ch):
        made += jumps[c]
    return made, clipped, s0, s1, s2, s3


@njit(inline="always")
def _clip(rt, cnt, jumps):
    """A compartment left below 0 is clipped: the jumps out of it are undone (from its
    first channels on) until it holds 0, which keeps sum N. Returns whether any was."""
    src, dst = rt.src, rt.dst
    K = cnt.shape[0] - 1
    clipped = False
    again = True
    while again:  # undo jumps out of compartments left below 0
        again = False
        for q in range(K):
            if cnt[q] < 0:
                clipped = True
                for c in range(jumps.shape[0]):
                    if src[c] == q and jumps[c] > 0 and cnt[q] < 0:
                        u_ = min(jumps[c], -cnt[q])
                        jumps[c] -= u_
                        cnt[q] += u_
                        cnt[dst[c]] -= u_
                        if cnt[dst[c]] < 0:
                            again = True
    return clipped
