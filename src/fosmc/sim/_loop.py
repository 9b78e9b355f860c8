"""The compiled closed loop: RK4 plant at dt, discrete controller every ``ratio`` steps."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..robots._linalg import spd_solve

OK, NONFINITE, Q_BOUND, TAU_BOUND = 0, 1, 2, 3

# Functions that take compiled functions as arguments are not cached: numba's cache
# index, keyed by dispatcher types, breaks when a later process adds an entry
# ("ReferenceError: underlying object has vanished"; numba issues #2956 and #9348).
# They compile in a few seconds per process; everything they call is cached.


@njit(cache=False, inline="always")
def _accel(plant, pp, ext, ep, t, q, qd, tau, M, h, L, tx, qdd):
    ext(t, q, qd, ep, tx)
    plant(pp, q, qd, M, h)
    for i in range(q.shape[0]):
        h[i] = tau[i] + tx[i] - h[i]
    spd_solve(M, h, L, qdd)


@njit(cache=False)
def run_loop(
    plant, pp, nominal, npar, ref, rp, ext, ep, law, gains, ops, adapt,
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
    k1q, k1v, k2q, k2v = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    k3q, k3v, k4q, k4v = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    qt, qdt = np.empty(n), np.empty(n)
    for k in range(n_steps + 1):
        t = k * dt
        ref(t, rp, qr, qdr, qddr)
        if k % ratio == 0 and k < n_steps:
            for i in range(n):  # measurement, with optional seeded noise
                qm[i] = q[i] + (noise[0] * np.random.standard_normal() if noise[0] > 0 else 0.0)  # noqa: NPY002
                qdm[i] = qd[i] + (noise[1] * np.random.standard_normal() if noise[1] > 0 else 0.0)  # noqa: NPY002
            nominal(npar, qm, qdm, Mn, hn)
            law(gains, ops, qm, qdm, qr, qdr, qddr, Mn, hn, adapt, tau, s, scratch)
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
        # RK4 with τ held (zero-order hold)
        _accel(plant, pp, ext, ep, t, q, qd, tau, M, h, L, tx, k1v)
        for i in range(n):
            k1q[i] = qd[i]
            qt[i] = q[i] + 0.5 * dt * k1q[i]
            qdt[i] = qd[i] + 0.5 * dt * k1v[i]
        _accel(plant, pp, ext, ep, t + 0.5 * dt, qt, qdt, tau, M, h, L, tx, k2v)
        for i in range(n):
            k2q[i] = qdt[i]
            qt[i] = q[i] + 0.5 * dt * k2q[i]
            qdt[i] = qd[i] + 0.5 * dt * k2v[i]
        _accel(plant, pp, ext, ep, t + 0.5 * dt, qt, qdt, tau, M, h, L, tx, k3v)
        for i in range(n):
            k3q[i] = qdt[i]
            qt[i] = q[i] + dt * k3q[i]
            qdt[i] = qd[i] + dt * k3v[i]
        _accel(plant, pp, ext, ep, t + dt, qt, qdt, tau, M, h, L, tx, k4v)
        for i in range(n):
            k4q[i] = qdt[i]
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])
    return OK, n_steps
