"""The lane engine's numerics: a chunk of a batch's runs integrated together, the run innermost.

:func:`fosmc.sim._batch_template.run_one` integrates one run at a time; its
plant (4 RK4 stages a step, each with the disturbance and the forward
dynamics) is about 90 % of a Case 2 run at control_dt = 1e-3, and half of it
is libm's sines and cosines, which stop LLVM from vectorising anything. Here
the W runs of a chunk are integrated together: each plant quantity is an
array (rows, W), the run last, and every loop over the runs calls only the
lane kernels of :mod:`fosmc.sim._lane_kernels` (arithmetic only, sines by
:func:`fosmc.sim.lane_math.sincos`), so that LLVM vectorises it: 8 runs an
instruction with AVX-512, 4 with AVX2. The metrics are accumulated the same
way (:func:`accumulate_lanes`). What is not vectorised is done run by run,
as :func:`run_one` does it, with the same code: the control tick
(measurement, the law through the inlined ``control_tick``, saturation,
delay), the divergence checks of a run that failed, and the traces.

The order of every operation is ``run_one``'s, so a run of the lane engine
differs from :func:`fosmc.simulate` only by the sines and cosines (within 2
ulp, :mod:`fosmc.sim.lane_math`) and by how LLVM contracts and vectorises
(fast-math): to rounding, not to the bit (the measured agreement:
:mod:`fosmc.sim.batch`). A run that diverges stops at once, as in
``run_one``: its status, step and state are stored, and its lane is set to
rest (zeros), so the lane loops go on over finite numbers.

The lane engine runs only drives without measurement noise (every run of a
chunk would need a generator of its own); :mod:`fosmc.sim.batch` sends noisy
batches to ``run_one``.

Names bound by :mod:`fosmc.sim._batch_bind`: ``_fwd_lane``, ``_ext_lane``,
``_ref_lanes`` (the twins), ``_tick`` (the single run's tick) and
``_lane_tick`` (which builds a run's NamedTuples for :func:`lane_tick`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._batch_template import SAT_TOL, STARTUP, STEADY
from ._template import NONFINITE, OK, Q_BOUND, TAU_BOUND

_fwd_lane = _ext_lane = _ref_lanes = _tick = _lane_tick = None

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


def accel_lanes(t, L, QT, QDT, OUT):
    """q̈ of every lane's plant at (QT, QDT) under L.TAU + τ_f + τ_d, into OUT (3, W)."""
    for l in range(QT.shape[1]):
        q0, q1, q2 = QT[0, l], QT[1, l], QT[2, l]
        v0, v1, v2 = QDT[0, l], QDT[1, l], QDT[2, l]
        e0, e1, e2 = _ext_lane(t, L.E, l, q0, q1, q2, v0, v1, v2)
        x0, x1, x2, ok = _fwd_lane(L.P, l, q0, q1, q2, v0, v1, v2,
                                   e0 + L.TAU[0, l], e1 + L.TAU[1, l], e2 + L.TAU[2, l])  # fmt: skip
        nan = 0.0 if ok else np.nan  # one select (three would stop the vectoriser)
        OUT[0, l] = x0 + nan
        OUT[1, l] = x1 + nan
        OUT[2, l] = x2 + nan


def rk4_lanes(t, dt, L):
    """One RK4 step of every lane (``run_one``'s stages, in its order)."""
    n, W = L.Q.shape[0], L.Q.shape[1]
    for i in range(n):
        for l in range(W):
            L.QT[i, l] = L.Q[i, l]
            L.QDT[i, l] = L.QD[i, l]
    for st in range(4):
        c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)  # RK4 nodes 0, ½, ½, 1
        accel_lanes(t + c * dt, L, L.QT, L.QDT, L.KV[st])
        for i in range(n):
            for l in range(W):
                L.KQ[st, i, l] = L.QDT[i, l]
        if st < 3:
            cn = 1.0 if st == 2 else 0.5
            for i in range(n):
                for l in range(W):
                    L.QT[i, l] = L.Q[i, l] + cn * dt * L.KQ[st, i, l]
                    L.QDT[i, l] = L.QD[i, l] + cn * dt * L.KV[st, i, l]
    for i in range(n):
        for l in range(W):
            L.Q[i, l] += dt / 6.0 * (L.KQ[0, i, l] + 2.0 * L.KQ[1, i, l] + 2.0 * L.KQ[2, i, l]
                                     + L.KQ[3, i, l])  # fmt: skip
            L.QD[i, l] += dt / 6.0 * (L.KV[0, i, l] + 2.0 * L.KV[1, i, l] + 2.0 * L.KV[2, i, l]
                                      + L.KV[3, i, l])  # fmt: skip


def accumulate_lanes(L, win, k, t):
    """``_accumulate`` of :mod:`fosmc.sim._batch_template` for every lane at sample k, time t.

    The same sums in the same order per lane, with the lanes innermost.
    """
    n, W = L.Q.shape[0], L.Q.shape[1]
    for l in range(W):
        L.ysum[l] = 0.0
        L.anysat[l] = 0.0
    for i in range(n):
        for l in range(W):
            L.ysum[l] += L.TAU[i, l] * L.TAU[i, l]
    for i in range(n):
        for l in range(W):
            e = L.Q[i, l] - L.QR[i, l]
            L.last_above[i, l] = k if abs(e) >= win.settle else L.last_above[i, l]
            sat = abs(L.TAU[i, l]) >= L.tmax[i, l] * (1.0 - SAT_TOL)
            L.saturated[i, l] += 1.0 if sat else 0.0
            L.anysat[l] = 1.0 if sat else L.anysat[l]
    for l in range(W):
        L.saturated[n, l] += L.anysat[l]
    for w in range(3):
        if w == STARTUP and not t < win.t_w:
            continue
        if w == STEADY and not t >= win.t_w:
            continue
        tp = L.wt[w, WT_PREV]
        for i in range(n):
            for l in range(W):
                e = L.Q[i, l] - L.QR[i, l]
                L.sse[w, i, l] += e * e
                a = abs(L.TAU[i, l])
                L.peak[w, i, l] = a if a > L.peak[w, i, l] else L.peak[w, i, l]
            if tp >= 0.0:
                for l in range(W):
                    L.tv[w, i, l] += abs(L.TAU[i, l] - L.prev[i, l])
        if tp >= 0.0:
            for l in range(W):
                L.effort[w, l] += (t - tp) * (L.ysum[l] + L.prev[n, l]) / 2.0
        else:
            L.wt[w, WT_FIRST] = t
        L.wt[w, WT_COUNT] += 1.0
        L.wt[w, WT_PREV] = t
    for i in range(n):
        for l in range(W):
            L.prev[i, l] = L.TAU[i, l]
    for l in range(W):
        L.prev[n, l] = L.ysum[l]


def lane_tick(tick, sensing, act, L, l, first, period, ws):
    """One control period of lane ``l``: ``run_one``'s measurement, tick, saturation and delay.

    ``tick`` and ``ws`` are the run's :class:`~fosmc.sim.tick.TickState` and
    :class:`~fosmc.sim._template.Workspace`; the applied torque goes to
    ``ws.tau`` and to ``L.TAU``. The lane engine's drives have no noise, so
    the noise terms of ``run_one`` are the zeros its draws give then.
    """
    n = ws.q.shape[0]
    q, qd, tau, qm, qdm = ws.q, ws.qd, ws.tau, ws.qm, ws.qdm
    qr, qdr, qddr = ws.qr, ws.qdr, ws.qddr
    cmd, pending, qm_prev, vf = ws.cmd, ws.pending, ws.qm_prev, ws.vf
    res, alpha = sensing.resolution, sensing.alpha
    tau_max, delay = act.tau_max, act.delay
    for i in range(n):
        q[i], qd[i] = L.Q[i, l], L.QD[i, l]
        qr[i], qdr[i], qddr[i] = L.QR[i, l], L.QDR[i, l], L.QDDR[i, l]
    for i in range(n):  # measurement: encoder, velocity (no noise: nq = nv = 0)
        nq, nv = 0.0, 0.0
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
        if cmd[i] > tau_max[i]:
            cmd[i] = tau_max[i]
        elif cmd[i] < -tau_max[i]:
            cmd[i] = -tau_max[i]
        if delay > 0:
            tau[i] = pending[i]
            pending[i] = cmd[i]
        else:
            tau[i] = cmd[i]
        L.TAU[i, l] = tau[i]


def _first_violation(L, l):
    """``run_one``'s status for lane ``l``'s sample: the first failed check, joint by joint."""
    for i in range(L.Q.shape[0]):
        q, qd, tau = L.Q[i, l], L.QD[i, l], L.TAU[i, l]
        if not (np.isfinite(q) and np.isfinite(qd) and np.isfinite(tau)):
            return NONFINITE
        if abs(q - L.QR[i, l]) > L.qb[l]:
            return Q_BOUND
        if abs(tau) > L.taub[l]:
            return TAU_BOUND
    return OK


def _flag_violations(L):
    """L.bad[l] = 1 where lane l's sample fails a check; the number of such live lanes."""
    n, W = L.Q.shape[0], L.Q.shape[1]
    for l in range(W):
        L.bad[l] = 0
    for i in range(n):
        for l in range(W):
            q, qd, tau = L.Q[i, l], L.QD[i, l], L.TAU[i, l]
            ok = (abs(q) < np.inf and abs(qd) < np.inf and abs(tau) < np.inf
                  and abs(q - L.QR[i, l]) <= L.qb[l] and abs(tau) <= L.taub[l])  # fmt: skip
            L.bad[l] |= 0 if ok else 1
    count = 0
    for l in range(W):
        count += L.bad[l] * L.alive[l]
    return count


def _stop(L, l, b, k, status, W, STATUS, KDIV):
    """Lane ``l`` (run b) diverged at step k: store its status, step and state; rest the lane."""
    STATUS[b] = status
    KDIV[b] = k
    for i in range(L.Q.shape[0]):
        W[WS_Q][b, i], W[WS_QD][b, i], W[WS_TAU][b, i] = L.Q[i, l], L.QD[i, l], L.TAU[i, l]
        L.Q[i, l], L.QD[i, l], L.TAU[i, l] = 0.0, 0.0, 0.0
    L.alive[l] = 0


def _record(L, l, b, k, t, TR, W):
    """Sample k of a traced lane into its trace slot (``run_one``'s ``Trace``, but A)."""
    j = L.traced[l]
    TR[0][j, k] = t
    for i in range(L.Q.shape[0]):
        TR[1][j, k, i], TR[2][j, k, i], TR[3][j, k, i] = L.Q[i, l], L.QD[i, l], L.QR[i, l]
        TR[4][j, k, i], TR[5][j, k, i] = L.TAU[i, l], W[WS_S][b, i]


def lanes_loop(bm, timing, win, bd, G, C, LC, S, LS, AD, TR, W, STATUS, KDIV, L, lo):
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
            for l in range(nl):
                if L.alive[l]:
                    _lane_tick(bm, bd, G, C, LC, S, LS, AD, W, L, lo + l, l, first, period)
            first = False
        for l in range(nl):
            if L.traced[l] >= 0 and L.alive[l]:
                _record(L, l, lo + l, k, t, TR, W)
        if _flag_violations(L) > 0:
            for l in range(nl):
                if L.bad[l] and L.alive[l]:
                    _stop(L, l, lo + l, k, _first_violation(L, l), W, STATUS, KDIV)
        for l in range(nl):
            if L.traced[l] >= 0 and L.alive[l]:
                j, b = L.traced[l], lo + l
                for m in range(AD.shape[1]):
                    TR[6][j, k, m] = AD[b, m]
        accumulate_lanes(L, win, k, t)
        if k == n_steps:
            break
        rk4_lanes(t, dt, L)
    for l in range(nl):
        if L.alive[l]:
            b = lo + l
            STATUS[b] = OK
            KDIV[b] = n_steps
            for i in range(n):
                W[WS_Q][b, i], W[WS_QD][b, i] = L.Q[i, l], L.QD[i, l]
                W[WS_TAU][b, i] = L.TAU[i, l]
