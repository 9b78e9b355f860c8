"""Joint states in, references out: the checks and the sampling, with no ROS in them.

:class:`JointMap` reads a ``sensor_msgs/JointState`` (its names, positions and
velocities) into fosmc's joint order, matching the joints by name, and refuses
a message that cannot be read (:class:`BadMessage`). :class:`TrajectorySampler`
samples a ``trajectory_msgs/JointTrajectory`` for q_d, q̇_d and q̈_d. Both take
plain sequences, so that they are tested without a ROS graph; the nodes pass
them the messages' fields.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["BadMessage", "JointMap", "TrajectorySampler", "default_joint_names"]


class BadMessage(ValueError):
    """A message that is refused: the text says what is wrong with it."""


def default_joint_names(robot: object) -> list[str]:
    """The joint names of a fosmc robot: its ``joint_names``, else ``joint1`` … ``jointn``.

    Parameters
    ----------
    robot : Manipulator
        A fosmc robot.

    Returns
    -------
    list of str
        One name per joint, in the robot's order.
    """
    names = getattr(robot, "joint_names", None)
    if names:
        return [str(x) for x in names]
    return [f"joint{i + 1}" for i in range(robot.n_dof)]


class JointMap:
    """Reads joint states into fosmc's order of ``names``, matching them by name.

    A message must name each of the joints exactly once (extra joints, such as
    a gripper's, are allowed and ignored), in any order, with one finite
    position and one finite velocity per name.

    Parameters
    ----------
    names : sequence of str
        The controlled joints, in fosmc's order.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names = [str(x) for x in names]
        if len(set(self.names)) != len(self.names) or not self.names:
            raise ValueError(f"joint names must be distinct and at least one, got {self.names}")
        self._last_order: tuple[str, ...] | None = None
        self._index = np.arange(len(self.names))

    def read(self, names: Sequence[str], position: Sequence[float],
             velocity: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """(q, q̇) in fosmc's order from a message's names, positions and velocities.

        Parameters
        ----------
        names : sequence of str
            The message's joint names.
        position, velocity : sequence of float
            The message's positions (rad) and velocities (rad/s), one per name.

        Returns
        -------
        q, qd : ndarray (n,)
            The positions and velocities of :attr:`names`, in that order.

        Raises
        ------
        BadMessage
            If the message is empty, a joint is missing or named twice, the
            lengths disagree, or a value is not finite.
        """
        names = tuple(names)
        if not names:
            raise BadMessage("empty joint state (no joint names)")
        p, v = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
        if p.shape != (len(names),) or v.shape != (len(names),):
            raise BadMessage(f"joint state names {len(names)} joints but has {p.size} positions "
                             f"and {v.size} velocities")  # fmt: skip
        if names != self._last_order:
            where = {}
            for i, x in enumerate(names):
                if x in where:
                    raise BadMessage(f"joint {x!r} is named twice")
                where[x] = i
            missing = [x for x in self.names if x not in where]
            if missing:
                raise BadMessage(f"joint state lacks {', '.join(map(repr, missing))} (it "
                                 f"names {', '.join(map(repr, names))}; expected "
                                 f"{self.names})")  # fmt: skip
            self._index = np.array([where[x] for x in self.names])
            self._last_order = names
        q, qd = p[self._index], v[self._index]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            bad = [self.names[i] for i in range(q.size)
                   if not (math.isfinite(q[i]) and math.isfinite(qd[i]))]  # fmt: skip
            raise BadMessage(f"joint state is not finite for {', '.join(map(repr, bad))}")
        return q, qd


class TrajectorySampler:
    """q_d, q̇_d, q̈_d of a joint trajectory at any time, by piecewise polynomials.

    Between two points the reference is the quintic that matches their
    positions, velocities and accelerations, if every point has all three; the
    cubic that matches positions and velocities, if every point has those; the
    straight line otherwise. Before the first point it is the first point (its
    time may be > 0: the arm waits there), after the last it holds the last
    position at rest, as ros2_control's joint trajectory controller does.

    Parameters
    ----------
    joint_names : sequence of str
        The trajectory's joints; each of ``names`` must be among them.
    times : sequence of float
        Each point's time from the start, s, strictly increasing, >= 0.
    positions : sequence of sequences
        Each point's positions, rad, in the order of ``joint_names``.
    velocities, accelerations : sequence of sequences, optional
        Each point's velocities and accelerations (all points, or none).
    names : sequence of str
        The controlled joints, in fosmc's order.
    start : float
        The trajectory's start time, s (on the controller's clock).
    """

    def __init__(self, joint_names: Sequence[str], times: Sequence[float],
                 positions: Sequence[Sequence[float]], velocities=None, accelerations=None,
                 *, names: Sequence[str], start: float = 0.0) -> None:  # fmt: skip
        jn = [str(x) for x in joint_names]
        if len(set(jn)) != len(jn):
            raise BadMessage(f"trajectory names a joint twice: {jn}")
        missing = [x for x in names if x not in jn]
        if missing:
            raise BadMessage(f"trajectory lacks joints {missing} (it names {jn})")
        idx = [jn.index(x) for x in names]
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.size == 0:
            raise BadMessage("trajectory has no points")
        if not (np.all(np.isfinite(t)) and t[0] >= 0 and np.all(np.diff(t) > 0)):
            raise BadMessage(f"trajectory times must be finite, >= 0 and increase, got {t}")

        def table(rows, what: str) -> np.ndarray | None:
            if rows is None or all(len(r) == 0 for r in rows):
                return None
            try:
                a = np.array([np.asarray(r, dtype=float) for r in rows])
            except ValueError:
                raise BadMessage(f"trajectory {what} have different lengths") from None
            if a.shape != (t.size, len(jn)):
                raise BadMessage(f"trajectory {what} must be {t.size} points of {len(jn)} "
                                 f"joints, got shape {a.shape}")  # fmt: skip
            if not np.all(np.isfinite(a)):
                raise BadMessage(f"trajectory {what} are not finite")
            return a[:, idx]

        self.t, self.start = t, float(start)
        self.p = table(positions, "positions")
        if self.p is None:
            raise BadMessage("trajectory points have no positions")
        self.v = table(velocities, "velocities")
        self.a = table(accelerations, "accelerations") if self.v is not None else None

    @property
    def end(self) -> float:
        """The time of the last point, s, on the controller's clock."""
        return self.start + float(self.t[-1])

    def sample(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at ``time``.

        Parameters
        ----------
        time : float
            s, on the controller's clock (the clock of ``start``).

        Returns
        -------
        q, qd, qdd : ndarray (n,)
            q_d, q̇_d, q̈_d, in fosmc's joint order.
        """
        t, p = self.t, self.p
        n = p.shape[1]
        tau = time - self.start
        if tau <= t[0] or t.size == 1:
            k = 0 if tau <= t[0] else t.size - 1
            return p[k].copy(), np.zeros(n), np.zeros(n)
        if tau >= t[-1]:
            return p[-1].copy(), np.zeros(n), np.zeros(n)
        k = int(np.searchsorted(t, tau, side="right")) - 1
        h = t[k + 1] - t[k]
        x = (tau - t[k]) / h
        p0, p1 = p[k], p[k + 1]
        if self.v is None:
            return p0 + x * (p1 - p0), (p1 - p0) / h, np.zeros(n)
        v0, v1 = self.v[k] * h, self.v[k + 1] * h  # in the unit interval
        if self.a is None:  # cubic Hermite
            c = (p0, v0, 3 * (p1 - p0) - 2 * v0 - v1, 2 * (p0 - p1) + v0 + v1)
        else:  # quintic Hermite
            a0, a1 = self.a[k] * h * h, self.a[k + 1] * h * h
            d = p1 - p0
            c = (p0, v0, a0 / 2, 10 * d - 6 * v0 - 4 * v1 - 1.5 * a0 + 0.5 * a1,
                 -15 * d + 8 * v0 + 7 * v1 + 1.5 * a0 - a1, 6 * d - 3 * v0 - 3 * v1 - 0.5 * a0
                 + 0.5 * a1)  # fmt: skip
        q = sum(ci * x**i for i, ci in enumerate(c))
        qd = sum(i * ci * x ** (i - 1) for i, ci in enumerate(c) if i >= 1) / h
        qdd = sum(i * (i - 1) * ci * x ** (i - 2) for i, ci in enumerate(c) if i >= 2) / (h * h)
        return q, qd, qdd
