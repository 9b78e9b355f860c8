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

The compiled functions read their parameter vectors with no bounds check, so
a vector that is too short would be read out of bounds and give a wrong
result with no error. :class:`Scenario` therefore checks every vector when it
is built: it must be finite, and, for a function whose parameters are
declared with :func:`register_params` (all the built-in ones are), of the
declared length for the scenario's number of joints.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numba import njit
from numba.extending import is_jitted

from ._inline import allocation_free
from ._kernel_params import ParamSpec, param_spec, register_params
from ._numba_env import require_jit
from ._validation import check_finite_array, check_positive, check_type

__all__ = [
    "ParamSpec",
    "Scenario",
    "joint_sinusoid",
    "no_external",
    "paper_case",
    "paper_external",
    "register_params",
    "sinusoid_reference",
]


@allocation_free
@njit(cache=True)
def sinusoid_reference(t, p, q, qd, qdd):
    """q_d,i = A_i cos(w t + φ_i) + b_i; ``p`` = [w, A (n), φ (n), b (n)].

    Parameters
    ----------
    t : float
        Time, s.
    p : ndarray, shape (1 + 3n,)
        [w (rad/s), A (n, rad), φ (n, rad), b (n, rad)].
    q, qd, qdd : ndarray, shape (n,)
        Out: q_d(t), q̇_d(t), q̈_d(t).
    """
    n = q.shape[0]
    w = p[0]
    for i in range(n):
        a, ph, b = p[1 + i], p[1 + n + i], p[1 + 2 * n + i]
        c, s = np.cos(w * t + ph), np.sin(w * t + ph)
        q[i] = a * c + b
        qd[i] = -a * w * s
        qdd[i] = -a * w * w * c


register_params(sinusoid_reference, lambda n: 1 + 3 * n, layout="[w, A (n), φ (n), b (n)]")


@allocation_free
@njit(cache=True)
def paper_external(t, q, qd, p, out):
    """τ_f + τ_d of Section 5, scaled by ``p`` = [uncertainty scale, disturbance scale].

    τ_f = [0.5 q̇1 + sin(3 q1), 1.3 q̇2 - 1.8 sin(2 q2), -1.8 q̇3 - 2 sin(q3)],
    τ_d = [20.5 sin(q̇1), 21.1 sin(q̇2), 10.15 sin(q̇3)] (N m).

    Parameters
    ----------
    t : float
        Time, s (not read).
    q, qd : ndarray, shape (3,)
        Joint state, rad and rad/s.
    p : ndarray, shape (2,)
        [uncertainty scale of τ_f, disturbance scale of τ_d].
    out : ndarray, shape (3,)
        Out: τ_f + τ_d, N m.
    """
    kf, kd = p[0], p[1]
    out[0] = kf * (0.5 * qd[0] + np.sin(3.0 * q[0])) + kd * 20.5 * np.sin(qd[0])
    out[1] = kf * (1.3 * qd[1] - 1.8 * np.sin(2.0 * q[1])) + kd * 21.1 * np.sin(qd[1])
    out[2] = kf * (-1.8 * qd[2] - 2.0 * np.sin(q[2])) + kd * 10.15 * np.sin(qd[2])


register_params(paper_external, 2, n_dof=3, layout="[uncertainty scale, disturbance scale]")


@allocation_free
@njit(cache=True)
def no_external(t, q, qd, p, out):
    """No uncertainty and no disturbance: writes 0 into ``out``.

    Parameters
    ----------
    t, q, qd, p
        As for :func:`paper_external`, not read; ``p`` may have any length, even 0.
    out : ndarray, shape (n,)
        Out: zeros.
    """
    out[:] = 0.0


register_params(no_external, None, layout="not read")


def _check_params(name: str, kernel: Callable, p: object, n: int) -> np.ndarray:
    """``p`` as a finite 1-D float64 vector of the length ``kernel`` declares for n joints."""
    arr = check_finite_array(name, p)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, shape (m,), got shape {arr.shape}")
    arr = np.ascontiguousarray(arr)
    spec = param_spec(kernel)
    if spec is None:
        return arr
    fname = getattr(kernel, "__name__", repr(kernel))
    if spec.n_dof is not None and n != spec.n_dof:
        raise ValueError(f"{fname} is written for {spec.n_dof} joints, "
                         f"but q0 has {n}")  # fmt: skip
    want = spec.expected_length(n)
    if want is not None and arr.size != want:
        layout = f" {spec.layout}" if spec.layout else ""
        joints = f"{n} joint" + ("s" if n != 1 else "")
        raise ValueError(f"{name} of {fname} must hold {want} values{layout} for {joints}, "
                         f"got {arr.size}")  # fmt: skip
    return arr


@dataclasses.dataclass(frozen=True)
class Scenario:
    """What the plant is asked to do, and what disturbs it.

    Parameters
    ----------
    reference, reference_params
        Compiled (numba) ``reference(t, p, q, qd, qdd)`` and its parameters,
        a finite vector.
    external, external_params
        Compiled (numba) ``external(t, q, qd, p, out)`` (τ_f + τ_d) and its
        parameters, a finite vector.
    q0, qd0 : array_like, shape (n,)
        Initial joint state (rad, rad/s), finite, ``n >= 1``.
    horizon : float
        Simulated time, s, > 0.
    name : str
        A label.

    Raises
    ------
    TypeError
        If ``reference`` or ``external`` is not a numba-compiled function, an
        array does not hold real numbers, or ``name`` is not a string.
    ValueError
        If ``horizon`` is not a finite positive number; ``q0`` is empty, not
        a vector, or not finite; ``qd0`` is not finite or not of the shape of
        ``q0``; a parameter vector is not finite, or not of the length that
        its function declares (see :func:`register_params`): 1 + 3n for
        :func:`sinusoid_reference`, 2 for :func:`paper_external`, which also
        needs n = 3.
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
        require_jit("a scenario (its compiled reference and disturbance)")
        for role in ("reference", "external"):
            f = getattr(self, role)
            if not is_jitted(f):
                raise TypeError(f"{role} must be a numba-compiled function (@njit), got {f!r}")
        if isinstance(self.horizon, (bool, np.bool_)):
            raise TypeError(f"horizon must be a number of seconds, got {self.horizon!r}")
        check_positive("horizon", self.horizon)
        check_type("name", self.name, str, "a str")
        q0 = check_finite_array("q0", self.q0)
        if q0.ndim != 1 or q0.size == 0:
            raise ValueError(f"q0 must be a non-empty vector, shape (n,) with n >= 1, "
                             f"got shape {q0.shape}")  # fmt: skip
        qd0 = check_finite_array("qd0", self.qd0)
        if qd0.shape != q0.shape:
            raise ValueError(f"qd0 must have the shape of q0, {q0.shape}, got {qd0.shape}")
        q0, qd0 = np.ascontiguousarray(q0), np.ascontiguousarray(qd0)
        n = q0.size
        rp = _check_params("reference_params", self.reference, self.reference_params, n)
        ep = _check_params("external_params", self.external, self.external_params, n)
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "qd0", qd0)
        object.__setattr__(self, "reference_params", rp)
        object.__setattr__(self, "external_params", ep)

    def check(self) -> None:
        """Check again that the arrays are finite (they may have been changed in place).

        :func:`fosmc.simulate` calls it before each run; the shapes cannot change.

        Raises
        ------
        ValueError
            If ``q0``, ``qd0`` or a parameter vector holds a NaN or infinite value.
        """
        for name in ("q0", "qd0", "reference_params", "external_params"):
            check_finite_array(name, getattr(self, name))

    @property
    def n_dof(self) -> int:
        """Number of joints."""
        return int(self.q0.size)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields changed.

        Parameters
        ----------
        **changes
            Fields and their new values (an unknown field is a TypeError).

        Returns
        -------
        Scenario
            Checked like any new scenario.
        """
        return dataclasses.replace(self, **changes)

    def reference_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q̇_d, q̈_d at times ``t``.

        Parameters
        ----------
        t : array_like (N,)
            Times, s.

        Returns
        -------
        q, qd, qdd : ndarray (N, n)
            The reference and its derivatives.
        """
        t = np.atleast_1d(np.asarray(t, float))
        out = [np.empty((t.size, self.n_dof)) for _ in range(3)]
        if is_jitted(self.reference) and t.size > 1:  # one compiled loop, not a call a sample
            _reference_loop(self.reference, t, self.reference_params, *out)
            return out[0], out[1], out[2]
        for k, tk in enumerate(t):
            self.reference(tk, self.reference_params, out[0][k], out[1][k], out[2][k])
        return out[0], out[1], out[2]


# The reference at many times: the kernel called sample by sample as from Python, in one
# compiled loop (a specialisation per kernel, compiled in memory: a function taking a
# dispatcher is not cached). Its flags are numba's defaults, as are those of a reference
# kernel called from Python, so the samples are those of the Python loop to the bit
# (tests/test_scenarios.py); the Python loop cost a realism run 0.11-0.2 s per 1e5 samples,
# more than the simulation.
@njit(fastmath=False, error_model="python")
def _reference_loop(ref, t, p, q, qd, qdd):
    for k in range(t.shape[0]):
        ref(t[k], p, q[k], qd[k], qdd[k])


# Section 5: q_d = [cos(πt/5) - 1, cos(πt/5 + π/2), cos(πt/5 + π/2) - 1], period 10 s.
PAPER_REFERENCE = np.array([np.pi / 5, 1, 1, 1, 0, np.pi / 2, np.pi / 2, -1, 0, -1], float)


def paper_case(case: int, horizon: float = 20.0) -> Scenario:
    """The paper's scenarios: 1, nominal plant; 2, with τ_f and τ_d of Section 5.

    Both track q_d of Section 5 from q(0) = (-0.2, -0.2, -0.2), q̇(0) = 0. The
    paper gives no horizon; the default 20 s is two periods of q_d.

    Parameters
    ----------
    case : {1, 2}
        1: no τ_f, τ_d (``external_params`` = [0, 0]); 2: both ([1, 1]).
    horizon : float
        Simulated time, s.

    Returns
    -------
    Scenario
        Case ``case`` over ``horizon``.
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

    Parameters
    ----------
    n_dof : int
        Number of joints n, >= 1.
    amplitude : float
        A, rad.
    period : float
        T, s, > 0.
    center : array_like, shape (n,), optional
        c, rad; default 0.
    initial_error : float
        q_d(0) - q(0) on every joint, rad.
    horizon : float
        Simulated time, s.

    Returns
    -------
    Scenario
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
