"""The lane engine's numerics: a chunk of a batch's runs integrated together, the run innermost.

:func:`fosmc.sim._batch_template.run_one` integrates one run at a time; its
plant (4 RK4 stages a step, each with the disturbance and the forward
dynamics) is about 90 % of a Case 2 run at control_dt = 1e-3, and half of it
is libm's sines and cosines, which stop LLVM from vectorising anything. Here
the W runs of a chunk are integrated together: each plant quantity is an
array (rows, W), the run last, and every loop over the runs calls only the
lane kernels of :mod:`fosmc.sim._lane_kernels` (arithmetic only, sines by
:func:`fosmc._lane_math.sincos`), so that LLVM vectorises it: 8 runs an
instruction with AVX-512, 4 with AVX2. The metrics are accumulated the same
way (:func:`accumulate_lanes`), and so is the control tick of the laws
whose twins exist (:mod:`fosmc.sim._lane_tick`). What is not vectorised is
done run by run, as :func:`run_one` does it, with the same code: the control
tick of every other law (measurement, the law through the inlined
``control_tick``, saturation, delay), the divergence checks of a run that
failed, and the traces.

The order of every operation is ``run_one``'s, so a run of the lane engine
differs from :func:`fosmc.simulate` only by the sines and cosines (within 2
ulp, :mod:`fosmc._lane_math`) and by fast-math (the loops over the lanes
neither reassociate nor contract to FMAs, :data:`LANE_FASTMATH`; the single
run's plant does both): to rounding, not to the bit (the measured
agreement: :mod:`fosmc.sim.batch`). Without fast-math, every operation of a
lane rounds as IEEE 754 says, alike in a loop's vector body and in its
scalar remainder, so a run's numbers do not depend on the runs around it,
the chunks or the threads. A
run that diverges stops at once, as in
``run_one``: its status, step and state are stored, and its lane is set to
rest (zeros), so the lane loops go on over finite numbers.

Each run draws its measurement noise from a generator of its own
(:mod:`fosmc.sim._lane_rng`), the stream numba's generator gives ``run_one``
for the same seed, to the bit.

Names bound by :mod:`fosmc.sim._lane_bind`: ``_fwd_lane``, ``_ext_lane``,
``_ref_lanes`` (the twins), ``_tick`` (the single run's tick) and
``_ticks``, the control tick of every live lane: run by run, through
``_lane_tick`` (which builds a run's NamedTuples for :func:`lane_tick`), or,
for a law and a nominal model with lane twins, vectorised
(:mod:`fosmc.sim._lane_tick`, its arrays ``T`` and ``SO``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._batch_template import SAT_TOL, STARTUP, STEADY
from ._template import NONFINITE, OK, Q_BOUND, TAU_BOUND
from .actuator import saturate

_fwd_lane = _ext_lane = _ref_lanes = _tick = _ticks = lane_measurement_noise = None
# The flags of the loops over the lanes: none, so that LLVM rounds a lane alike in a loop's
# vector body and in its scalar remainder. Reassociation reorders the two differently, and so
# does contraction: with FMA allowed, a run alone and the same run in a batch of 11 differed
# in the 15th digit of their chattering, in one compile and not in another.
LANE_FASTMATH = False

# The fields of fosmc.sim._template.Workspace that the lane loop reads by index (W[...][b]).
WS_Q, WS_QD, WS_TAU, WS_S = 0, 1, 2, 3
# The windows' shared sample bookkeeping, rows of Lanes.wt: samples, first and last time.
WT_COUNT, WT_FIRST, WT_PREV = 0, 1, 2


class Lanes(NamedTuple):
    """A chunk's arrays, the run (lane) last; made by :func:`fosmc.sim.batch` per chunk."""

    P: np.ndarray  # (p, W): the plants' parameter vectors
    E: np.ndarray  # (m, W): the disturbance's parameters
    R: np.ndarray  # (r, W): the reference's parameters
    Q: np.ndarray  # (n, W): the state
    QD: np.ndarray
    TAU: np.ndarray  # (n, W): the applied torque
    QT: np.ndarray  # (n, W): an RK4 stage's state
    QDT: np.ndarray
    QR: np.ndarray  # (n, W): q_d, q̇_d, q̈_d at t
    QDR: np.ndarray
    QDDR: np.ndarray
    KQ: np.ndarray  # (4, n, W): RK4 slopes
    KV: np.ndarray
    tmax: np.ndarray  # (n, W): τ_max
    qb: np.ndarray  # (W,): the divergence bounds on |q - q_d| and |τ|
    taub: np.ndarray
    alive: np.ndarray  # (W,) int64: 1 while the run goes on
    bad: np.ndarray  # (W,) int64: scratch of the checks
    traced: np.ndarray  # (W,) int64: the run's trace slot, -1 if none
    sse: np.ndarray  # (3, n, W): the accumulators of fosmc.sim._batch_template, run last
    peak: np.ndarray  # (3, n, W)
    tv: np.ndarray  # (3, n, W)
    effort: np.ndarray  # (3, W)
    last_above: np.ndarray  # (n, W) int64
    saturated: np.ndarray  # (n + 1, W)
    prev: np.ndarray  # (n + 1, W): the last sample's τ and Σ τ²
    ysum: np.ndarray  # (W,): scratch, this sample's Σ τ²
    anysat: np.ndarray  # (W,): scratch, 1 if a joint of this sample is saturated
    wt: np.ndarray  # (3, 3): per window, samples, first and last sample time (-1: none yet)
    MT: np.ndarray  # (W, 624) uint64: each lane's Mersenne Twister (fosmc.sim._lane_rng)
    IDX: np.ndarray  # (W,) int64: its position
    SPARE: np.ndarray  # (2, W): its normal draws' spare, a flag and the value


def accel_lanes(t, L, QT, QDT, OUT):
    """q̈ of every lane's plant at (QT, QDT) under L.TAU + τ_f + τ_d, into OUT (3, W)."""
    for ln in range(QT.shape[1]):
        q0, q1, q2 = QT[0, ln], QT[1, ln], QT[2, ln]
        v0, v1, v2 = QDT[0, ln], QDT[1, ln], QDT[2, ln]
        e0, e1, e2 = _ext_lane(t, L.E, ln, q0, q1, q2, v0, v1, v2)
        f0, f1, f2 = e0 + L.TAU[0, ln], e1 + L.TAU[1, ln], e2 + L.TAU[2, ln]
        x0, x1, x2, ok = _fwd_lane(L.P, ln, q0, q1, q2, v0, v1, v2, f0, f1, f2)
        nan = 0.0 if ok else np.nan  # one select (three would stop the vectoriser)
        OUT[0, ln] = x0 + nan
        OUT[1, ln] = x1 + nan
        OUT[2, ln] = x2 + nan


def rk4_lanes(t, dt, L):
    """One RK4 step of every lane (``run_one``'s stages, in its order)."""
    n, W = L.Q.shape[0], L.Q.shape[1]
    for i in range(n):
        for ln in range(W):
            L.QT[i, ln] = L.Q[i, ln]
            L.QDT[i, ln] = L.QD[i, ln]
    for st in range(4):
        c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)  # RK4 nodes 0, ½, ½, 1
        accel_lanes(t + c * dt, L, L.QT, L.QDT, L.KV[st])
        for i in range(n):
            for ln in range(W):
                L.KQ[st, i, ln] = L.QDT[i, ln]
        if st < 3:
            cn = 1.0 if st == 2 else 0.5
            for i in range(n):
                for ln in range(W):
                    L.QT[i, ln] = L.Q[i, ln] + cn * dt * L.KQ[st, i, ln]
                    L.QDT[i, ln] = L.QD[i, ln] + cn * dt * L.KV[st, i, ln]
    for i in range(n):
        for ln in range(W):
            L.Q[i, ln] += dt / 6.0 * (L.KQ[0, i, ln] + 2.0 * L.KQ[1, i, ln] + 2.0 * L.KQ[2, i, ln]
                                     + L.KQ[3, i, ln])  # fmt: skip
            L.QD[i, ln] += dt / 6.0 * (L.KV[0, i, ln] + 2.0 * L.KV[1, i, ln] + 2.0 * L.KV[2, i, ln]
                                      + L.KV[3, i, ln])  # fmt: skip


def accumulate_lanes(L, win, k, t):
    """``_accumulate`` of :mod:`fosmc.sim._batch_template` for every lane at sample k, time t.

    The same sums in the same order per lane, with the lanes innermost.
    """
    n, W = L.Q.shape[0], L.Q.shape[1]
    for ln in range(W):
        L.ysum[ln] = 0.0
        L.anysat[ln] = 0.0
    for i in range(n):
        for ln in range(W):
            L.ysum[ln] += L.TAU[i, ln] * L.TAU[i, ln]
    for i in range(n):
        for ln in range(W):
            e = L.Q[i, ln] - L.QR[i, ln]
            L.last_above[i, ln] = k if abs(e) >= win.settle else L.last_above[i, ln]
            sat = abs(L.TAU[i, ln]) >= L.tmax[i, ln] * (1.0 - SAT_TOL)
            L.saturated[i, ln] += 1.0 if sat else 0.0
            L.anysat[ln] = 1.0 if sat else L.anysat[ln]
    for ln in range(W):
        L.saturated[n, ln] += L.anysat[ln]
    for w in range(3):
        if w == STARTUP and not t < win.t_w:
            continue
        if w == STEADY and not t >= win.t_w:
            continue
        tp = L.wt[w, WT_PREV]
        for i in range(n):
            for ln in range(W):
                e = L.Q[i, ln] - L.QR[i, ln]
                L.sse[w, i, ln] += e * e
                a = abs(L.TAU[i, ln])
                L.peak[w, i, ln] = a if a > L.peak[w, i, ln] else L.peak[w, i, ln]
            if tp >= 0.0:
                for ln in range(W):
                    L.tv[w, i, ln] += abs(L.TAU[i, ln] - L.prev[i, ln])
        if tp >= 0.0:
            for ln in range(W):
                L.effort[w, ln] += (t - tp) * (L.ysum[ln] + L.prev[n, ln]) / 2.0
        else:
            L.wt[w, WT_FIRST] = t
        L.wt[w, WT_COUNT] += 1.0
        L.wt[w, WT_PREV] = t
    for i in range(n):
        for ln in range(W):
            L.prev[i, ln] = L.TAU[i, ln]
    for ln in range(W):
        L.prev[n, ln] = L.ysum[ln]


def lane_tick(tick, sensing, act, L, ln, first, period, ws):
    """One control period of lane ``ln``: ``run_one``'s measurement, tick, saturation and delay.

    ``tick`` and ``ws`` are the run's :class:`~fosmc.sim.tick.TickState` and
    :class:`~fosmc.sim._template.Workspace`; the applied torque goes to
    ``ws.tau`` and to ``L.TAU``. The noise is drawn from the lane's own
    generator, which draws what numba's draws for ``run_one`` (:mod:`fosmc.sim._lane_rng`).
    """
    n = ws.q.shape[0]
    q, qd, tau, qm, qdm = ws.q, ws.qd, ws.tau, ws.qm, ws.qdm
    qr, qdr, qddr = ws.qr, ws.qdr, ws.qddr
    cmd, pending, qm_prev, vf = ws.cmd, ws.pending, ws.qm_prev, ws.vf
    res, alpha = sensing.resolution, sensing.alpha
    tau_max, delay, inv_speed = act.tau_max, act.delay, act.inv_speed
    for i in range(n):
        q[i], qd[i] = L.Q[i, ln], L.QD[i, ln]
        qr[i], qdr[i], qddr[i] = L.QR[i, ln], L.QDR[i, ln], L.QDDR[i, ln]
    for i in range(n):  # measurement: encoder, seeded noise, velocity
        nq, nv = lane_measurement_noise(sensing.noise, L.MT, L.IDX, L.SPARE, ln)
        qi = q[i]
        if res[i] > 0.0:
            qi = res[i] * np.floor(qi / res[i] + 0.5)
        qm[i] = qi + nq
        if sensing.difference:
            if first:
                qm_prev[i] = qm[i]
            raw = (qm[i] - qm_prev[i]) / period
            vf[i] = alpha * vf[i] + (1.0 - alpha) * raw
            qm_prev[i] = qm[i]
            qdm[i] = vf[i]
        else:
            qdm[i] = qd[i] + nv
    for i in range(n):
        cmd[i] = tau[i]
    _tick(tick, qm, qdm, qr, qdr, qddr)
    for i in range(n):
        cmd[i] = saturate(cmd[i], tau_max[i], inv_speed[i], qd[i])
        if delay > 0:
            tau[i] = pending[i]
            pending[i] = cmd[i]
        else:
            tau[i] = cmd[i]
        L.TAU[i, ln] = tau[i]


def _first_violation(L, ln):
    """``run_one``'s status for lane ``ln``'s sample: the first failed check, joint by joint."""
    for i in range(L.Q.shape[0]):
        q, qd, tau = L.Q[i, ln], L.QD[i, ln], L.TAU[i, ln]
        if not (np.isfinite(q) and np.isfinite(qd) and np.isfinite(tau)):
            return NONFINITE
        if abs(q - L.QR[i, ln]) > L.qb[ln]:
            return Q_BOUND
        if abs(tau) > L.taub[ln]:
            return TAU_BOUND
    return OK


def _flag_violations(L):
    """L.bad[ln] = 1 where lane l's sample fails a check; the number of such live lanes."""
    n, W = L.Q.shape[0], L.Q.shape[1]
    for ln in range(W):
        L.bad[ln] = 0
    for i in range(n):
        for ln in range(W):
            q, qd, tau = L.Q[i, ln], L.QD[i, ln], L.TAU[i, ln]
            ok = (abs(q) < np.inf and abs(qd) < np.inf and abs(tau) < np.inf
                  and abs(q - L.QR[i, ln]) <= L.qb[ln] and abs(tau) <= L.taub[ln])  # fmt: skip
            L.bad[ln] |= 0 if ok else 1
    count = 0
    for ln in range(W):
        count += L.bad[ln] * L.alive[ln]
    return count


def _stop(L, ln, b, k, status, W, STATUS, KDIV):
    """Lane ``ln`` (run b) diverged at step k: store its status, step and state; rest the lane."""
    STATUS[b] = status
    KDIV[b] = k
    for i in range(L.Q.shape[0]):
        W[WS_Q][b, i], W[WS_QD][b, i], W[WS_TAU][b, i] = L.Q[i, ln], L.QD[i, ln], L.TAU[i, ln]
        L.Q[i, ln], L.QD[i, ln], L.TAU[i, ln] = 0.0, 0.0, 0.0
    L.alive[ln] = 0


def _record(L, ln, b, k, t, TR, W):
    """Sample k of a traced lane into its trace slot (``run_one``'s ``Trace``, but A)."""
    j = L.traced[ln]
    TR[0][j, k] = t
    for i in range(L.Q.shape[0]):
        TR[1][j, k, i], TR[2][j, k, i], TR[3][j, k, i] = L.Q[i, ln], L.QD[i, ln], L.QR[i, ln]
        TR[4][j, k, i], TR[5][j, k, i] = L.TAU[i, ln], W[WS_S][b, i]


def lanes_loop(bm, timing, win, bd, G, C, LC, S, LS, AD, TR, W, STATUS, KDIV, L, T, SO, lo):
    """Simulate the chunk's lanes (runs lo, lo + 1, ...) to the end or their divergence."""
    n, nl = L.Q.shape[0], L.Q.shape[1]
    dt, ratio, n_steps = timing.dt, timing.ratio, timing.n_steps
    period = ratio * dt
    wait = 0
    first = True
    for k in range(n_steps + 1):
        t = k * dt
        _ref_lanes(t, L.R, L.QR, L.QDR, L.QDDR)
        wait -= 1
        if wait < 0 and k < n_steps:
            wait = ratio - 1
            _ticks(bm, bd, G, C, LC, S, LS, AD, W, L, T, SO, lo, first, period)
            first = False
        for ln in range(nl):
            if L.traced[ln] >= 0 and L.alive[ln]:
                _record(L, ln, lo + ln, k, t, TR, W)
        if _flag_violations(L) > 0:
            for ln in range(nl):
                if L.bad[ln] and L.alive[ln]:
                    _stop(L, ln, lo + ln, k, _first_violation(L, ln), W, STATUS, KDIV)
        for ln in range(nl):
            if L.traced[ln] >= 0 and L.alive[ln]:
                j, b = L.traced[ln], lo + ln
                for m in range(AD.shape[1]):
                    TR[6][j, k, m] = AD[b, m]
        accumulate_lanes(L, win, k, t)
        if k == n_steps:
            break
        rk4_lanes(t, dt, L)
    for ln in range(nl):
        if L.alive[ln]:
            b = lo + ln
            STATUS[b] = OK
            KDIV[b] = n_steps
            for i in range(n):
                W[WS_Q][b, i], W[WS_QD][b, i] = L.Q[i, ln], L.QD[i, ln]
                W[WS_TAU][b, i] = L.TAU[i, ln]
