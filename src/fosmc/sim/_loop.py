"""The compiled closed loop: RK4 plant at dt, discrete controller every ``ratio`` steps."""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from ..fractional._kernels import FASTMATH

OK, NONFINITE, Q_BOUND, TAU_BOUND = 0, 1, 2, 3

# Functions that take compiled functions as arguments are not cached: numba's cache
# index, keyed by dispatcher types, breaks when a later process adds an entry
# ("ReferenceError: underlying object has vanished"; numba issues #2956 and #9348).
# The loop compiles per process (see loop_for); everything it calls is cached.


@functools.cache
def loop_for(fwd, law, nominal):
    """The compiled loop for a plant's forward dynamics, a control law and a nominal model.

    ``fwd`` (``DynamicsKernel.forward_dynamics()``), ``law`` (``ControllerKernel.law``)
    and ``nominal`` (the nominal model's ``mass_bias``) are inlined at numba-IR
    level into the loop, which is compiled with the laws' fast-math flags
    (``fosmc.fractional._kernels.FASTMATH``: reassociation and contraction, no
    assumption of finite values, so the divergence checks stay exact); the plant's
    ``mass_bias``, the reference and the disturbance are arguments.

    Why: a compiled function called through an argument is not inlined, and its
    arrays are passed as structs at every call. Measured on Case 2 with
    AFoFxNTSM (20 s at dt = control_dt = 1e-4), the loop took 0.29 s with
    everything an argument, 0.23 s with the forward dynamics inlined (the AKB
    model then keeps M and h in registers) and 0.21 s with the law inlined as
    well (benchmarks/bench_closed_loop.py gives today's figure). The price is
    compile time: about 9 s per process and combination, instead of 3 s.
    """
    fwd_inline = njit(inline="always")(fwd.py_func)
    law_inline = njit(inline="always")(law.py_func)
    nominal_inline = njit(inline="always")(nominal.py_func)

    @njit(inline="always")
    def _accel(plant, pp, ext, ep, t, q, qd, tau, M, h, L, tx, qdd):
        """q̈ of the true plant under τ + τ_f + τ_d (eq. 5); ``tx`` receives the sum."""
        ext(t, q, qd, ep, tx)
        for i in range(q.shape[0]):
            tx[i] += tau[i]
        fwd_inline(plant, pp, q, qd, tx, M, h, L, qdd)

    @njit(cache=False, fastmath=FASTMATH)
    def run_loop(
        plant, pp, npar, ref, rp, ext, ep, gains, ops, adapt,
        q0, qd0, dt, ratio, n_steps, tau_max, q_bound, tau_bound, noise, seed,
        T, Q, QD, QR, TAU, S, A,
    ):  # fmt: skip
        """Simulate ``n_steps`` steps; fill the output arrays; return (status, step index)."""
        n = q0.shape[0]
        np.random.seed(seed)  # noqa: NPY002 - numba: the legacy API is its compiled RNG
        q, qd = q0.copy(), qd0.copy()
        tau, s = np.zeros(n), np.zeros(n)
        qr, qdr, qddr = np.empty(n), np.empty(n), np.empty(n)
        M, h, L, tx = np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n)
        Mn, hn = np.empty((n, n)), np.empty(n)
        qm, qdm = np.empty(n), np.empty(n)
        scratch = np.empty((5, n))
        KQ, KV = np.empty((4, n)), np.empty((4, n))  # RK4 stage slopes of q and q̇
        c = np.array([0.0, 0.5, 0.5, 1.0])  # RK4 nodes
        qt, qdt = np.empty(n), np.empty(n)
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
                _accel(plant, pp, ext, ep, t + c[st] * dt, qt, qdt, tau, M, h, L, tx, KV[st])
                for i in range(n):
                    KQ[st, i] = qdt[i]
                if st < 3:
                    for i in range(n):
                        qt[i] = q[i] + c[st + 1] * dt * KQ[st, i]
                        qdt[i] = qd[i] + c[st + 1] * dt * KV[st, i]
            for i in range(n):
                q[i] += dt / 6.0 * (KQ[0, i] + 2.0 * KQ[1, i] + 2.0 * KQ[2, i] + KQ[3, i])
                qd[i] += dt / 6.0 * (KV[0, i] + 2.0 * KV[1, i] + 2.0 * KV[2, i] + KV[3, i])
        return OK, n_steps

    return run_loop
