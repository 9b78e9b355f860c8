"""The compiled closed loop: RK4 plant at dt, discrete controller every ``ratio`` steps."""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from .._inline import inlined
from ..fractional._kernels import FASTMATH

OK, NONFINITE, Q_BOUND, TAU_BOUND = 0, 1, 2, 3

# Functions that take compiled functions as arguments are not cached: numba's cache
# index, keyed by dispatcher types, breaks when a later process adds an entry
# ("ReferenceError: underlying object has vanished"; numba issues #2956 and #9348).
# The loop compiles per process (see loop_for); everything it calls is cached.

# Rows of the loop's workspace W (see workspace()): vectors of length n.
(_Q, _QD, _TAU, _S, _QR, _QDR, _QDDR, _H, _TX, _HN, _QM, _QDM, _QT, _QDT) = range(14)
_SCRATCH = 14  # 5 rows: the law's scratch
_KQ = 19  # 4 rows: RK4 stage slopes of q
_KV = 23  # 4 rows: RK4 stage slopes of q̇
_ROWS = 27


def workspace(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The loop's scratch: ``W`` (27, n) of vectors and ``WM`` (3, n, n): M, L, M̂.

    The caller allocates it, so that the loop allocates nothing and can be
    compiled without numba's reference counting (see :func:`loop_for`).
    """
    return np.zeros((_ROWS, n)), np.zeros((3, n, n))


@functools.cache
def loop_for(fwd, law, nominal):
    """The compiled loop for a plant's forward dynamics, a control law and a nominal model.

    ``fwd`` (``DynamicsKernel.forward_dynamics()``), ``law`` (``ControllerKernel.law``)
    and ``nominal`` (the nominal model's ``mass_bias``) are inlined at numba-IR
    level into the loop if they are marked allocation-free (:mod:`fosmc._inline`:
    all of fosmc's laws and closed-form models are); otherwise they are called.
    The loop is compiled with the laws' fast-math flags
    (``fosmc.fractional._kernels.FASTMATH``: reassociation and contraction, no
    assumption of finite values, so the divergence checks stay exact); the plant's
    ``mass_bias``, the reference and the disturbance are arguments (pass them
    through :func:`fosmc._inline.own_nrt`).

    Why: a compiled function called through an argument is not inlined, and its
    arrays are passed as structs at every call. Measured on Case 2 with
    AFoFxNTSM (20 s at dt = control_dt = 1e-4), the loop took 0.29 s with
    everything an argument, 0.23 s with the forward dynamics inlined (the AKB
    model then keeps M and h in registers) and 0.21 s with the law inlined as
    well, and 0.18 s compiled without reference counting (below). The price is
    compile time: about 9 s per process and combination, instead of 3 s.
    (benchmarks/bench_closed_loop.py gives today's figure.)

    The loop is compiled with ``_nrt=False``: it allocates nothing (the caller
    passes :func:`workspace`), so it needs none of numba's reference counting.
    With it, every array view (``KV[st]``, ``scratch[0]``, ``ops[0]``) and every
    call through a function argument (the reference, the disturbance) costs an
    atomic increment and decrement of the array's meminfo. A profile (perf) of
    the loop above put a quarter of its time in ``NRT_incref``/``NRT_decref``;
    numba's pruning pass cannot remove refcount pairs split across branches and
    loops (numba issue #2350, where a maintainer shows the same ``_nrt=False``
    remedy). Without it the loop went from 0.21-0.23 to 0.18 s. Everything the
    loop calls that is not inlined (the reference, the disturbance, the URDF
    tree's ``mass_bias``, a user's law) is compiled with reference counting as usual; none of them
    returns an array, so no ownership crosses the boundary.
    """
    fwd_inline, law_inline, nominal_inline = inlined(fwd), inlined(law), inlined(nominal)

    @njit(inline="always")
    def _accel(plant, pp, ext, ep, t, q, qd, tau, M, h, L, tx, qdd):
        """q̈ of the true plant under τ + τ_f + τ_d (eq. 5); ``tx`` receives the sum."""
        ext(t, q, qd, ep, tx)
        for i in range(q.shape[0]):
            tx[i] += tau[i]
        fwd_inline(plant, pp, q, qd, tx, M, h, L, qdd)

    @njit(cache=False, fastmath=FASTMATH, _nrt=False)
    def run_loop(
        plant, pp, npar, ref, rp, ext, ep, gains, ops, adapt,
        q0, qd0, dt, ratio, n_steps, tau_max, q_bound, tau_bound, noise, seed,
        T, Q, QD, QR, TAU, S, A, W, WM,
    ):  # fmt: skip
        """Simulate ``n_steps`` steps; fill the output arrays; return (status, step index).

        ``W, WM`` is :func:`workspace`; the loop allocates nothing.
        """
        n = q0.shape[0]
        np.random.seed(seed)  # noqa: NPY002 - numba: the legacy API is its compiled RNG
        q, qd, tau, s = W[_Q], W[_QD], W[_TAU], W[_S]
        qr, qdr, qddr = W[_QR], W[_QDR], W[_QDDR]
        h, tx, hn, qm, qdm, qt, qdt = W[_H], W[_TX], W[_HN], W[_QM], W[_QDM], W[_QT], W[_QDT]
        scratch = W[_SCRATCH : _SCRATCH + 5]
        KQ, KV = W[_KQ : _KQ + 4], W[_KV : _KV + 4]  # RK4 stage slopes of q and q̇
        M, L, Mn = WM[0], WM[1], WM[2]
        for i in range(n):
            q[i], qd[i], tau[i], s[i] = q0[i], qd0[i], 0.0, 0.0
        wait = 0  # steps until the next control tick (a counter: no integer division a step)
        for k in range(n_steps + 1):
            t = k * dt
            ref(t, rp, qr, qdr, qddr)
            wait -= 1
            if wait < 0 and k < n_steps:
                wait = ratio - 1
                for i in range(n):  # measurement, with optional seeded noise
                    nq = noise[0] * np.random.standard_normal() if noise[0] > 0 else 0.0  # noqa: NPY002
                    nv = noise[1] * np.random.standard_normal() if noise[1] > 0 else 0.0  # noqa: NPY002
                    qm[i] = q[i] + nq
                    qdm[i] = qd[i] + nv
                nominal_inline(npar, qm, qdm, Mn, hn)
                law_inline(gains, ops, qm, qdm, qr, qdr, qddr, Mn, hn, adapt, tau, s, scratch)
                for i in range(n):
                    if tau[i] > tau_max[i]:
                        tau[i] = tau_max[i]
                    elif tau[i] < -tau_max[i]:
                        tau[i] = -tau_max[i]
            # record the state at t and the torque applied over [t, t + dt)
            T[k] = t
            for i in range(n):
                Q[k, i], QD[k, i], QR[k, i], TAU[k, i], S[k, i] = q[i], qd[i], qr[i], tau[i], s[i]
                if not (np.isfinite(q[i]) and np.isfinite(qd[i]) and np.isfinite(tau[i])):
                    return NONFINITE, k
                if abs(q[i] - qr[i]) > q_bound:
                    return Q_BOUND, k
                if abs(tau[i]) > tau_bound:
                    return TAU_BOUND, k
            for j in range(adapt.shape[0]):
                A[k, j] = adapt[j]
            if k == n_steps:
                break
            # RK4 with τ held (zero-order hold). One call site of the dynamics, so that
            # the inlined forward dynamics is compiled once (a third of the compile time).
            for i in range(n):
                qt[i] = q[i]
                qdt[i] = qd[i]
            for st in range(4):
                c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)  # RK4 nodes 0, ½, ½, 1
                _accel(plant, pp, ext, ep, t + c * dt, qt, qdt, tau, M, h, L, tx, KV[st])
                for i in range(n):
                    KQ[st, i] = qdt[i]
                if st < 3:
                    cn = 1.0 if st == 2 else 0.5
                    for i in range(n):
                        qt[i] = q[i] + cn * dt * KQ[st, i]
                        qdt[i] = qd[i] + cn * dt * KV[st, i]
            for i in range(n):
                q[i] += dt / 6.0 * (KQ[0, i] + 2.0 * KQ[1, i] + 2.0 * KQ[2, i] + KQ[3, i])
                qd[i] += dt / 6.0 * (KV[0, i] + 2.0 * KV[1, i] + 2.0 * KV[2, i] + KV[3, i])
        return OK, n_steps

    return run_loop
