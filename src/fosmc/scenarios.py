r"""Scenarios: reference trajectory, uncertainty and disturbance, initial state, horizon.

A scenario's functions are compiled (numba ``@njit``) plain functions, so the
simulator calls them with no Python in the loop:

- ``reference(t, p, q, qd, qdd)`` writes q_d(t), q̇_d(t), q̈_d(t) into the three
  (n,) arrays, with parameters ``p`` (a float64 array);
- ``external(t, q, qd, p, out)`` writes τ_f + τ_d, the torque that the plant
  receives besides the control (eq. 5), into ``out``.

The controller never sees ``external``: it is part of the true plant only.
Your own functions may allocate arrays; the built-in ones do not, and are
marked :func:`fosmc._inline.allocation_free`, which lets the loop skip numba's
reference counting around them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numba import njit

from ._inline import allocation_free
from ._validation import check_positive

__all__ = ["Scenario", "joint_sinusoid", "paper_case", "paper_external", "sinusoid_reference"]


@allocation_free
@njit(cache=True)
def sinusoid_reference(t, p, q, qd, qdd):
    """q_d,i = A_i cos(w t + φ_i) + b_i; ``p`` = [w, A (n), φ (n), b (n)]."""
    n = q.shape[0]
    w = p[0]
    for i in range(n):
        a, ph, b = p[1 + i], p[1 + n + i], p[1 + 2 * n + i]
        c, s = np.cos(w * t + ph), np.sin(w * t + ph)
        q[i] = a * c + b
        qd[i] = -a * w * s
        qdd[i] = -a * w * w * c


@allocation_free
@njit(cache=True)
def paper_external(t, q, qd, p, out):
    """τ_f + τ_d of Section 5, scaled by ``p`` = [uncertainty scale, disturbance scale].

    τ_f = [0.5 q̇1 + sin(3 q1), 1.3 q̇2 - 1.8 sin(2 q2), -1.8 q̇3 - 2 sin(q3)],
    τ_d = [20.5 sin(q̇1), 21.1 sin(q̇2), 10.15 sin(q̇3)] (N m).
    """
    kf, kd = p[0], p[1]
    out[0] = kf * (0.5 * qd[0] + np.sin(3.0 * q[0])) + kd * 20.5 * np.sin(qd[0])
    out[1] = kf * (1.3 * qd[1] - 1.8 * np.sin(2.0 * q[1])) + kd * 21.1 * np.sin(qd[1])
    out[2] = kf * (-1.8 * qd[2] - 2.0 * np.sin(q[2])) + kd * 10.15 * np.sin(qd[2])


@allocation_free
@njit(cache=True)
def no_external(t, q, qd, p, out):
    """No uncertainty and no disturbance."""
    out[:] = 0.0


@dataclasses.dataclass(frozen=True)
class Scenario:
    """What the plant is asked to do, and what disturbs it.

    Parameters
    ----------
    reference, reference_params
        Compiled ``reference(t, p, q, qd, qdd)`` and its parameters.
    external, external_params
        Compiled ``external(t, q, qd, p, out)`` (τ_f + τ_d) and its parameters.
    q0, qd0 : array_like, shape (n,)
        Initial joint state (rad, rad/s).
    horizon : float
        Simulated time, s.
    name : str
        A label.
    """

    reference: Callable
    reference_params: np.ndarray
    external: Callable
    external_params: np.ndarray
    q0: np.ndarray
    qd0: np.ndarray
    horizon: float = 20.0
    name: str = "scenario"

    def __post_init__(self) -> None:
        check_positive("horizon", self.horizon)
        q0 = np.asarray(self.q0, dtype=float)
        qd0 = np.asarray(self.qd0, dtype=float)
        if q0.ndim != 1 or qd0.shape != q0.shape or not np.all(np.isfinite(q0)):
            raise ValueError(f"q0 and qd0 must be finite of one shape (n,), got {q0}, {qd0}")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "qd0", qd0)
        object.__setattr__(self, "reference_params", np.asarray(self.reference_params, float))
        object.__setattr__(self, "external_params", np.asarray(self.external_params, float))

    @property
    def n_dof(self) -> int:
        """Number of joints."""
        return int(self.q0.size)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def reference_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q̇_d, q̈_d at times ``t`` (N,), each of shape (N, n)."""
        t = np.atleast_1d(np.asarray(t, float))
        out = [np.empty((t.size, self.n_dof)) for _ in range(3)]
        for k, tk in enumerate(t):
            self.reference(tk, self.reference_params, out[0][k], out[1][k], out[2][k])
        return out[0], out[1], out[2]


# Section 5: q_d = [cos(πt/5) - 1, cos(πt/5 + π/2), cos(πt/5 + π/2) - 1], period 10 s.
PAPER_REFERENCE = np.array([np.pi / 5, 1, 1, 1, 0, np.pi / 2, np.pi / 2, -1, 0, -1], float)


def paper_case(case: int, horizon: float = 20.0) -> Scenario:
    """The paper's scenarios: 1, nominal plant; 2, with τ_f and τ_d of Section 5.

    Both track q_d of Section 5 from q(0) = (-0.2, -0.2, -0.2), q̇(0) = 0. The
    paper gives no horizon; the default 20 s is two periods of q_d.
    """
    if case not in (1, 2):
        raise ValueError(f"case must be 1 or 2, got {case!r}")
    ext = np.array([0.0, 0.0]) if case == 1 else np.array([1.0, 1.0])
    return Scenario(
        sinusoid_reference, PAPER_REFERENCE, paper_external, ext,
        np.full(3, -0.2), np.zeros(3), horizon, f"paper case {case}",
    )  # fmt: skip


def joint_sinusoid(
    n_dof: int,
    *,
    amplitude: float = 0.5,
    period: float = 10.0,
    center: np.ndarray | None = None,
    initial_error: float = 0.1,
    horizon: float = 10.0,
) -> Scenario:
    """A joint-space sinusoid for any arm: q_d,i = c_i + A cos(2π t / T + iπ/n).

    The phases are spread over the joints; q(0) = q_d(0) - ``initial_error``;
    no uncertainty and no disturbance (add them with ``replace``).
    """
    if int(n_dof) != n_dof or n_dof < 1:
        raise ValueError(f"n_dof must be a positive integer, got {n_dof!r}")
    c = np.zeros(n_dof) if center is None else np.asarray(center, float).reshape(n_dof)
    w = 2 * np.pi / check_positive("period", period)
    phase = np.pi * np.arange(n_dof) / n_dof
    p = np.concatenate([[w], np.full(n_dof, amplitude), phase, c])
    q0 = c + amplitude * np.cos(phase) - initial_error
    return Scenario(sinusoid_reference, p, no_external, np.zeros(1), q0, np.zeros(n_dof),
                    horizon, f"joint sinusoid, {n_dof} joints")  # fmt: skip
