"""The lane twins of the AKB PUMA 560's forward dynamics and nominal model (the lane engine).

:func:`akb_accel_lane` repeats the arithmetic of
:func:`fosmc.robots._puma560_akb.akb_forward_dynamics` (friction, then
M⁻¹ (f - C q̇ - G) with the generated Coriolis terms and the adjugate solve)
for lane ``ln`` of a parameter array (37, W), the run innermost, with the
sines of :func:`fosmc._lane_math.sincos`, so that a loop over the lanes
vectorises (:mod:`fosmc.sim._lane_template`; the registry of twins is
:data:`fosmc.sim._lane_kernels.LANE_TWINS`). It never raises: where the
kernel raises (M not positive definite) it returns ``ok`` False.

:func:`akb_nominal_lane` is the twin of :func:`fosmc.robots._puma560_akb.akb_mass_bias`,
the nominal model M̂(q), ĥ(q, q̇) the control laws read (eq. 7), for the lane
engine's vectorised control tick (:mod:`fosmc.sim._lane_tick`).
"""

from __future__ import annotations

from numba import njit

from .._lane_math import sincos
from ._linalg import solve3_entries
from ._puma560_akb import P_COULOMB, P_GRAVITY, P_VISCOUS, gravity_entries, mass_matrix_entries
from ._puma560_akb_coriolis import coriolis_torque_trig

_FM = {"reassoc", "contract", "nsz"}  # the AKB kernels' flags (fosmc.robots._puma560_akb)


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


@njit(cache=True, fastmath=_FM, inline="always")
def akb_nominal_lane(P, ln, q0, q1, q2, v0, v1, v2):
    """M̂(q) and ĥ(q, q̇) of the AKB PUMA (lane ``ln`` of ``P``): a 9-tuple.

    The arithmetic of :func:`fosmc.robots._puma560_akb.akb_mass_bias`, the
    nominal model of the control laws (eq. 7), in its order: (a11, a12, a13,
    a22, a23, a33) of M̂, then ĥ = G + C q̇ + B q̇ + T_c sign(q̇), each entry
    the gravity term, plus the Coriolis term, plus the friction.
    """
    c = _column(P, ln)
    s2, c2 = sincos(q1)
    s3, c3 = sincos(q2)
    s23, c23 = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3
    a11, a12, a13, a22, a23, a33 = mass_matrix_entries(s2, c2, s3, c3, s23, c23, c)
    w0, w1, w2 = coriolis_torque_trig(s2, c2, s3, c3, s23, c23, (v0, v1, v2), c)
    G1, G2 = gravity_entries(s2, c2, s23, c23, c, P_GRAVITY)
    h0 = (0.0 + w0) + (c[P_VISCOUS] * v0 + c[P_COULOMB] * _sign(v0))
    h1 = (G1 + w1) + (c[P_VISCOUS + 1] * v1 + c[P_COULOMB + 1] * _sign(v1))
    h2 = (G2 + w2) + (c[P_VISCOUS + 2] * v2 + c[P_COULOMB + 2] * _sign(v2))
    return a11, a12, a13, a22, a23, a33, h0, h1, h2
