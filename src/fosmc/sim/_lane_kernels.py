"""The lane engine's kernels: the lane twins of kernels of fosmc, and their registry.

The lane engine (:mod:`fosmc.sim._lane_template`) integrates the plants of a
chunk of runs together, each quantity an array (rows, W) whose last index is
the run (the lane), so that LLVM vectorises the loop over the lanes. Its
kernels read lane ``ln`` of those arrays and return scalars; they call no
libm function (:func:`fosmc._lane_math.sincos` instead), allocate
nothing and never raise, so that the loop around them has no call, no exit
and no branch LLVM cannot turn into a select.

Each is the lane twin of one scalar kernel of fosmc, whose arithmetic it
repeats in the same order (only the sines and cosines differ, within 2 ulp):

- ``akb_accel_lane`` (in :mod:`fosmc.robots._puma560_akb_lanes`, beside the
  robot it twins): ``akb_forward_dynamics`` of the AKB PUMA 560 (Armstrong,
  Khatib & Burdick 1986; eq. 5 of the paper);
- :func:`paper_external_lane`: :func:`fosmc.scenarios.paper_external` (τ_f + τ_d of
  Section 5); :func:`no_external_lane`: :func:`fosmc.scenarios.no_external`;
- :func:`sinusoid_reference_lanes`: :func:`fosmc.scenarios.sinusoid_reference`
  (every lane at once: it is called once a step, compiled on its own with
  the lane loops' flags, :data:`fosmc.sim._lane_template.LANE_FASTMATH`).

:data:`LANE_TWINS` maps a scalar kernel's qualified name to its twin's (a
dotted path, which the generated lane driver imports); a batch whose
kernels all have twins runs on the lane engine. Its control tick is
vectorised too where the law and the nominal model have twins
(:mod:`fosmc.sim._lane_tick`): ``akb_nominal_lane`` for the AKB PUMA's
``akb_mass_bias``, and ``fosmc_lanes`` and ``afosmc_lanes``
(:mod:`fosmc.control._fosmc_law_lanes`) for FoFxNTSM's and AFoFxNTSM's SOE
laws; the registry names them by path only, as the generated driver imports
them (the controllers stand above the simulator).
"""

from __future__ import annotations

from numba import njit

from .._lane_math import sincos

LANE_TWINS = {
    "fosmc.robots._puma560_akb.akb_forward_dynamics":
        "fosmc.robots._puma560_akb_lanes.akb_accel_lane",
    "fosmc.scenarios.paper_external": f"{__name__}.paper_external_lane",
    "fosmc.scenarios.no_external": f"{__name__}.no_external_lane",
    "fosmc.scenarios.sinusoid_reference": f"{__name__}.sinusoid_reference_lanes",
    # the vectorised control tick's (fosmc.sim._lane_tick): the nominal model, the laws
    "fosmc.robots._puma560_akb.akb_mass_bias":
        "fosmc.robots._puma560_akb_lanes.akb_nominal_lane",
    "fosmc.control._fosmc_law.afosmc_law_soe": "fosmc.control._fosmc_law_lanes.afosmc_lanes",
    "fosmc.control._fosmc_law.fosmc_law_soe": "fosmc.control._fosmc_law_lanes.fosmc_lanes",
}  # fmt: skip


def twin_of(kernel) -> str | None:
    """The dotted path of ``kernel``'s lane twin, or None (``kernel``: a numba dispatcher)."""
    py = getattr(kernel, "py_func", None)
    if py is None:
        return None
    return LANE_TWINS.get(f"{py.__module__}.{py.__qualname__}")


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


@njit(cache=True, fastmath=False, error_model="numpy", nogil=True)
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
