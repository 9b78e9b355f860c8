"""The lane engine's kernels: a robot model, a disturbance and a reference, one lane at a time.

The lane engine (:mod:`fosmc.sim._lane_template`) integrates the plants of a
chunk of runs together, each quantity an array (rows, W) whose last index is
the run (the lane), so that LLVM vectorises the loop over the lanes. Its
kernels read lane ``ln`` of those arrays and return scalars; they call no
libm function (:func:`fosmc.sim.lane_math.sincos` instead), allocate
nothing and never raise, so that the loop around them has no call, no exit
and no branch LLVM cannot turn into a select.

Each is the lane twin of one scalar kernel of fosmc, whose arithmetic it
repeats in the same order (only the sines and cosines differ, within 2 ulp):

- :func:`akb_accel_lane`: :func:`fosmc.robots._puma560_akb.akb_forward_dynamics`
  (the AKB PUMA 560 of Armstrong, Khatib & Burdick 1986, eq. 5 of the paper);
- :func:`paper_external_lane`: :func:`fosmc.scenarios.paper_external` (τ_f + τ_d of
  Section 5); :func:`no_external_lane`: :func:`fosmc.scenarios.no_external`;
- :func:`sinusoid_reference_lanes`: :func:`fosmc.scenarios.sinusoid_reference`
  (every lane at once: it is called once a step, compiled on its own with
  the lane loops' flags, :data:`fosmc.sim._lane_template.LANE_FASTMATH`).

:data:`LANE_TWINS` maps a scalar kernel's qualified name to its twin's name;
a batch whose kernels all have twins runs on the lane engine.
"""

from __future__ import annotations

from numba import njit

from ..robots._linalg import solve3_entries
from ..robots._puma560_akb import (
    P_COULOMB,
    P_GRAVITY,
    P_VISCOUS,
    gravity_entries,
    mass_matrix_entries,
)
from ..robots._puma560_akb_coriolis import coriolis_torque_trig
from .lane_math import sincos

_FM = {"reassoc", "contract", "nsz"}  # the AKB kernels' flags (fosmc.robots._puma560_akb)

LANE_TWINS = {
    "fosmc.robots._puma560_akb.akb_forward_dynamics": "akb_accel_lane",
    "fosmc.scenarios.paper_external": "paper_external_lane",
    "fosmc.scenarios.no_external": "no_external_lane",
    "fosmc.scenarios.sinusoid_reference": "sinusoid_reference_lanes",
}


def twin_of(kernel) -> str | None:
    """The name of ``kernel``'s lane twin in this module, or None (a numba dispatcher)."""
    py = getattr(kernel, "py_func", None)
    if py is None:
        return None
    return LANE_TWINS.get(f"{py.__module__}.{py.__qualname__}")


@njit(cache=True, inline="always")
def _sign(v):
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


@njit(cache=True, fastmath=_FM, inline="always")
def _column(P, ln):
    """Lane ``ln`` of the AKB parameter rows (37, W) as a tuple (no array view, no refcount)."""
    return (P[0, ln], P[1, ln], P[2, ln], P[3, ln], P[4, ln], P[5, ln], P[6, ln], P[7, ln],
            P[8, ln], P[9, ln], P[10, ln], P[11, ln], P[12, ln], P[13, ln], P[14, ln], P[15, ln],
            P[16, ln], P[17, ln], P[18, ln], P[19, ln], P[20, ln], P[21, ln], P[22, ln],
            P[23, ln], P[24, ln], P[25, ln], P[26, ln], P[27, ln], P[28, ln], P[29, ln],
            P[30, ln], P[31, ln], P[32, ln], P[33, ln], P[34, ln], P[35, ln],
            P[36, ln])  # fmt: skip


@njit(cache=True, fastmath=_FM, inline="always")
def akb_accel_lane(P, ln, q0, q1, q2, v0, v1, v2, f0, f1, f2):
    """q̈ of the AKB PUMA (lane ``ln`` of ``P``) under the joint torques f; (x0, x1, x2, ok).

    The arithmetic of ``akb_forward_dynamics`` with ``forward_kernel``: friction
    B q̇ + T_c sign(q̇) off f, then M⁻¹ (f - C q̇ - G). ``ok`` is False where that
    kernel raises (M not positive definite); the lane loop then stores NaN.
    """
    c = _column(P, ln)
    g0 = f0 - (c[P_VISCOUS] * v0 + c[P_COULOMB] * _sign(v0))
    g1 = f1 - (c[P_VISCOUS + 1] * v1 + c[P_COULOMB + 1] * _sign(v1))
    g2 = f2 - (c[P_VISCOUS + 2] * v2 + c[P_COULOMB + 2] * _sign(v2))
    s2, c2 = sincos(q1)
    s3, c3 = sincos(q2)
    s23, c23 = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3
    a11, a12, a13, a22, a23, a33 = mass_matrix_entries(s2, c2, s3, c3, s23, c23, c)
    w0, w1, w2 = coriolis_torque_trig(s2, c2, s3, c3, s23, c23, (v0, v1, v2), c)
    G1, G2 = gravity_entries(s2, c2, s23, c23, c, P_GRAVITY)
    return solve3_entries(a11, a12, a13, a22, a23, a33, g0 - w0, g1 - w1 - G1, g2 - w2 - G2)


@njit(cache=True, inline="always")
def paper_external_lane(t, E, ln, q0, q1, q2, v0, v1, v2):
    """τ_f + τ_d of Section 5 for lane ``ln`` (``E`` (2, W) the two scales): a 3-tuple, N m."""
    kf, kd = E[0, ln], E[1, ln]
    s0 = sincos(3.0 * q0)[0]
    s1 = sincos(2.0 * q1)[0]
    s2 = sincos(q2)[0]
    return (kf * (0.5 * v0 + s0) + kd * 20.5 * sincos(v0)[0],
            kf * (1.3 * v1 - 1.8 * s1) + kd * 21.1 * sincos(v1)[0],
            kf * (-1.8 * v2 - 2.0 * s2) + kd * 10.15 * sincos(v2)[0])  # fmt: skip


@njit(cache=True, inline="always")
def no_external_lane(t, E, ln, q0, q1, q2, v0, v1, v2):
    """No uncertainty and no disturbance: (0, 0, 0)."""
    return 0.0, 0.0, 0.0


@njit(cache=True, fastmath={"contract"}, error_model="numpy", nogil=True)
def sinusoid_reference_lanes(t, R, QR, QDR, QDDR):
    """q_d, q̇_d, q̈_d of :func:`fosmc.scenarios.sinusoid_reference` for every lane at t.

    ``R`` (1 + 3n, W) holds each lane's [w, A (n), φ (n), b (n)]; the outputs are (n, W).
    """
    n, W = QR.shape[0], QR.shape[1]
    for i in range(n):
        for ln in range(W):
            w = R[0, ln]
            a, ph, b = R[1 + i, ln], R[1 + n + i, ln], R[1 + 2 * n + i, ln]
            s, c = sincos(w * t + ph)
            QR[i, ln] = a * c + b
            QDR[i, ln] = -a * w * s
            QDDR[i, ln] = -a * w * w * c
