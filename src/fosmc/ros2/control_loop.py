"""What the controller node does each control period, with no ROS in it.

:class:`ControlLoop` holds a controller's :meth:`~fosmc.control.Controller.runtime`,
the reference (the scenario's own, or a :class:`~fosmc.ros2.joints.TrajectorySampler`),
the node's own torque limits, and the record of the run. :meth:`ControlLoop.command`
is one control period: the reference at the state's time, one ``step`` of the law
with the torque the node applied last (after its clamp, ``applied=``), then the
clamp. :meth:`ControlLoop.safe` is the documented safe command for a stale state.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim import SimulationResult
from .joints import JointMap, TrajectorySampler, default_joint_names

__all__ = ["ON_STALE", "ControlLoop", "Record"]

ON_STALE = ("zero", "hold")


class Record:
    """The last ``capacity`` control periods of a run, in preallocated arrays.

    Parameters
    ----------
    capacity : int
        Periods kept (the oldest are dropped past it), >= 1.
    n : int
        Joints.
    k : int
        Adaptive estimates.
    """

    def __init__(self, capacity: int, n: int, k: int) -> None:
        self.capacity, self.count = max(int(capacity), 1), 0
        c = self.capacity
        self.t = np.zeros(c)
        self.q, self.qd, self.q_ref, self.tau, self.s = (np.zeros((c, n)) for _ in range(5))
        self.adaptive = np.zeros((c, k))

    def add(self, t, q, qd, q_ref, tau, s, adaptive) -> None:
        """Append one period (time s, state, reference, applied torque, s, estimates).

        Parameters
        ----------
        t, q, qd, q_ref, tau, s, adaptive
            The period's time and vectors.
        """
        i = self.count % self.capacity
        self.t[i] = t
        self.q[i], self.qd[i], self.q_ref[i], self.tau[i], self.s[i] = q, qd, q_ref, tau, s
        self.adaptive[i] = adaptive
        self.count += 1

    def result(self, settings: dict) -> SimulationResult:
        """The record as a :class:`~fosmc.SimulationResult` (samples in time order).

        Parameters
        ----------
        settings : dict
            The result's settings.

        Returns
        -------
        SimulationResult
            One sample per control period, at increasing times (a repeated time is dropped).
        """
        m = min(self.count, self.capacity)
        order = (np.arange(m) + (self.count - m)) % self.capacity
        t = self.t[order]
        keep = np.concatenate([[True], np.diff(t) > 0]) if m else np.zeros(0, bool)
        idx = order[keep]
        return SimulationResult(self.t[idx], self.q[idx], self.qd[idx], self.q_ref[idx],
                                self.tau[idx], self.s[idx], self.adaptive[idx],
                                dict(settings))  # fmt: skip


class ControlLoop:
    """A controller in a node's loop (see the module docstring).

    Parameters
    ----------
    controller : Controller
        Gains and law.
    robot : Manipulator
        The controller's model of the arm.
    control_dt : float
        The control period, s.
    horizon : float
        The longest run, s: the fractional operators are fitted over it.
    tau_max : float or array (n,)
        The node's clamp, N m, > 0 (``inf`` for none); the law is told the clamped torque.
    scenario : Scenario, optional
        The reference q_d(t); None for a trajectory (:meth:`set_trajectory`), and until one
        arrives, the first measured position, held.
    joint_names : sequence of str, optional
        The joints in the robot's order; default :func:`~fosmc.ros2.joints.default_joint_names`.
    on_stale : {"zero", "hold"}
        The safe command: zero torque, or the last applied torque held.
    record : int
        Periods to record (0 for none).
    """

    def __init__(self, controller, robot, control_dt: float, horizon: float, *,
                 tau_max=math.inf, scenario=None, joint_names=None, on_stale: str = "zero",
                 record: int = 0) -> None:  # fmt: skip
        if on_stale not in ON_STALE:
            raise ValueError(f"on_stale must be one of {ON_STALE}, got {on_stale!r}")
        n = robot.n_dof
        if scenario is not None and scenario.n_dof != n:
            raise ValueError(f"scenario has {scenario.n_dof} joints, robot has {n}")
        self.runtime = controller.runtime(robot, control_dt=control_dt, horizon=horizon)
        self.controller, self.robot, self.n_dof = controller, robot, n
        self.control_dt, self.horizon = float(control_dt), float(horizon)
        names = default_joint_names(robot) if joint_names is None else list(joint_names)
        if len(names) != n:
            raise ValueError(f"joint_names must name the robot's {n} joints, got {names}")
        self.joints = JointMap(names)
        tm = np.broadcast_to(np.asarray(tau_max, dtype=float), (n,)).copy()
        if not np.all(tm > 0):
            raise ValueError(f"tau_max must lie in (0, inf], got {tau_max!r}")
        self.tau_max, self.scenario, self.on_stale = tm, scenario, on_stale
        self.trajectory: TrajectorySampler | None = None
        self.record = Record(record, n, self.runtime.state.adapt.size) if record else None
        self._ref = tuple(np.zeros(n) for _ in range(3))
        self._out = np.zeros(n)
        self.reset()

    def reset(self) -> None:
        """Start over: the law's state, zero applied torque, no held position."""
        self.runtime.reset()
        self.applied = np.zeros(self.n_dof)
        self.hold: np.ndarray | None = None
        self.last_stamp: int | None = None

    def set_trajectory(self, sampler: TrajectorySampler | None) -> None:
        """Follow ``sampler`` from now on (None: hold the position).

        Parameters
        ----------
        sampler : TrajectorySampler or None
            The trajectory, with its start on the clock of :meth:`command`'s ``t``.
        """
        self.trajectory = sampler

    def stamp(self, stamp_ns: int) -> str:
        """Classify a state's stamp against the last one: ``"new"``, ``"repeat"`` or ``"back"``.

        ``"back"`` is a jump back in time (a restarted plant, a replayed log): the
        caller resets (:meth:`reset`). A ``"new"`` stamp becomes the last one.

        Parameters
        ----------
        stamp_ns : int
            The state's stamp, ns.

        Returns
        -------
        str
            The class of the stamp.
        """
        last = self.last_stamp
        if last is not None and stamp_ns == last:
            return "repeat"
        if last is not None and stamp_ns < last:
            return "back"
        self.last_stamp = stamp_ns
        return "new"

    def reference(self, t: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q̇_d, q̈_d at ``t`` (s); ``q`` is the measured position, held before any reference.

        Parameters
        ----------
        t : float
            Time, s (the scenario's time, or the trajectory's clock).
        q : ndarray (n,)
            The measured position.

        Returns
        -------
        q, qd, qdd : ndarray (n,)
            The reference.
        """
        qr, qdr, qddr = self._ref
        if self.scenario is not None:
            sc = self.scenario
            sc.reference(t, sc.reference_params, qr, qdr, qddr)
            return qr, qdr, qddr
        if self.trajectory is not None:
            return self.trajectory.sample(t)
        if self.hold is None:
            self.hold = np.array(q, dtype=float)
        qr[:], qdr[:], qddr[:] = self.hold, 0.0, 0.0
        return qr, qdr, qddr

    def command(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """One control period: the clamped torque for the state (q, q̇) measured at ``t``.

        Parameters
        ----------
        t : float
            The state's time, s.
        q, qd : ndarray (n,)
            The measured state.

        Returns
        -------
        ndarray (n,)
            The torque to send, N m, within the limits (the law is told it next period).

        Raises
        ------
        ValueError
            If the law's command is not finite (the caller sends :meth:`safe` then).
        """
        qr, qdr, qddr = self.reference(t, q)
        out = self._out
        self.runtime.step(q, qd, qr, qdr, qddr, applied=self.applied, out=out)
        np.clip(out, -self.tau_max, self.tau_max, out=out)
        self.applied = out.copy()
        if self.record is not None:
            st = self.runtime.state
            self.record.add(t, q, qd, qr, self.applied, st.s, st.adapt)
        return self.applied

    def safe(self) -> np.ndarray:
        """The safe command of a stale state: zero torque, or the last applied one (``on_stale``).

        Returns
        -------
        ndarray (n,)
            The torque to send; the law is told it at the next :meth:`command`.
        """
        if self.on_stale == "zero":
            self.applied = np.zeros(self.n_dof)
        return self.applied.copy()

    def settings(self) -> dict:
        """The record's settings (controller, gains, robot, periods, limits).

        Returns
        -------
        dict
            Plain data, as in a result of :func:`fosmc.simulate`.
        """
        sc = self.scenario
        return {"controller": self.controller.name, "gains": self.controller.gains_dict(),
                "scenario": sc.name if sc is not None else "trajectory",
                "robot": type(self.robot).__name__, "control_dt": self.control_dt,
                "dt": self.control_dt, "horizon": self.horizon,
                "tau_max": self.tau_max.tolist(), "engine": "ros2"}  # fmt: skip
