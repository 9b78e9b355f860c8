r"""Condition 8: a start without the one-sample torque of the singular Riemann–Liouville term.

With ε(0) ≠ 0, the term δ3 D^α ε of the law (20) holds ε(0) t^-α / Γ(1-α),
which is unbounded at t = 0: sampled at the first tick it gives a torque of
thousands of N m for one control period (2.4 kN m at joint 3 with the paper's
gains in Case 2). A drive cannot give it, and a practitioner would not ask.

The option chosen here removes the cause rather than the symptom: the
controller tracks a reference q_r that *starts at the measured state* and
blends smoothly into q_d,

.. math::

    q_r(t) = q_d(t) + (\Delta q + \Delta\dot q\, t)\, w(t / T_b), \qquad
    w(\tau) = 1 - 10\tau^3 + 15\tau^4 - 6\tau^5 \ (0 \le \tau \le 1), \ 0 \text{ after},

with Δq = q(0) - q_d(0) and Δq̇ = q̇(0) - q̇_d(0). Since w(0) = 1 and
w'(0) = w''(0) = 0, q_r(0) = q(0), q̇_r(0) = q̇(0) and q̈_r(0) = q̈_d(0): the error
ε = q - q_r starts at 0 with ε̇(0) = 0, so every fractional term of the surface
(9) and the law (20) starts from zero and there is no impulse; since
w(1) = w'(1) = w''(1) = 0, q_r joins q_d at T_b with continuous velocity and
acceleration, and is q_d exactly afterwards. The blend time T_b is
:data:`BLEND_TIME` = 0.5 s, inside the start-up window [0, 1 s), so the steady
window measures the tracking of q_d itself. The start-up window of such a
run is reported against q_d too (``rms_startup_qd``), since the error to q_r
alone would flatter it.

Two other remedies were weighed and not taken: FoFxNTSM's
``first_sample="mean"`` only softens the first sample, and initialising the
fractional history consistently with ε(0) changes the paper's operator;
neither applies to ATDENTSM. The blend applies to every controller alike.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..._inline import allocation_free
from ...scenarios import Scenario, register_params, sinusoid_reference

__all__ = ["BLEND_TIME", "blended_scenario", "blended_sinusoid_reference"]

BLEND_TIME = 0.5  # s


@allocation_free
@njit(cache=True)
def blended_sinusoid_reference(t, p, q, qd, qdd):
    """q_d of :func:`fosmc.scenarios.sinusoid_reference` plus a quintic blend from q(0).

    Parameters
    ----------
    t : float
        Time, s.
    p : ndarray
        [T_b, Δq (n), Δq̇ (n), w, A (n), φ (n), b (n)]; see the module text.
    q, qd, qdd : ndarray, shape (n,)
        Written: q_r, q̇_r, q̈_r.
    """
    n = q.shape[0]
    tb = p[0]
    o = 1 + 2 * n
    w = p[o]
    tau = t / tb
    if tau < 1.0:
        t2, t3 = tau * tau, tau * tau * tau
        bl = 1.0 - 10.0 * t3 + 15.0 * t3 * tau - 6.0 * t3 * t2
        dbl = (-30.0 * t2 + 60.0 * t3 - 30.0 * t3 * tau) / tb
        ddbl = (-60.0 * tau + 180.0 * t2 - 120.0 * t3) / (tb * tb)
    else:
        bl = dbl = ddbl = 0.0
    for i in range(n):
        a, ph, b = p[o + 1 + i], p[o + 1 + n + i], p[o + 1 + 2 * n + i]
        c, s = np.cos(w * t + ph), np.sin(w * t + ph)
        dq, dv = p[1 + i], p[1 + n + i]
        off = dq + dv * t
        q[i] = a * c + b + off * bl
        qd[i] = -a * w * s + dv * bl + off * dbl
        qdd[i] = -a * w * w * c + 2.0 * dv * dbl + off * ddbl


register_params(
    blended_sinusoid_reference,
    lambda n: 2 + 5 * n,
    layout="[T_b, Δq (n), Δq̇ (n), w, A (n), φ (n), b (n)]",
)


def blended_scenario(
    scenario: Scenario, q_measured: np.ndarray | None = None, blend_time: float = BLEND_TIME
) -> Scenario:
    """``scenario`` with a reference that starts at the measured state and blends into q_d.

    Parameters
    ----------
    scenario : Scenario
        A scenario on :func:`fosmc.scenarios.sinusoid_reference` (the paper's cases).
    q_measured : array_like, optional
        The position the controller reads at t = 0 (an encoder's quantized
        q(0), say); default the true ``scenario.q0``.
    blend_time : float
        T_b, s, > 0.

    Returns
    -------
    Scenario
        Same plant side (q0, qd0, external, horizon); the reference is
        :func:`blended_sinusoid_reference`.
    """
    if scenario.reference is not sinusoid_reference:
        raise ValueError("blended_scenario needs a scenario on fosmc.scenarios.sinusoid_reference")
    if not (np.isfinite(blend_time) and blend_time > 0):
        raise ValueError(f"blend_time must be a finite number of seconds > 0, got {blend_time!r}")
    q0 = scenario.q0 if q_measured is None else np.asarray(q_measured, dtype=float)
    if q0.shape != scenario.q0.shape or not np.all(np.isfinite(q0)):
        raise ValueError(f"q_measured must be finite of shape {scenario.q0.shape}, got {q0!r}")
    qd_r, qdd_r, _ = scenario.reference_at(np.array([0.0]))
    dq = q0 - qd_r[0]
    dv = scenario.qd0 - qdd_r[0]
    p = np.concatenate([[float(blend_time)], dq, dv, scenario.reference_params])
    return scenario.replace(
        reference=blended_sinusoid_reference,
        reference_params=p,
        name=f"{scenario.name}, blended start ({blend_time:g} s)",
    )
