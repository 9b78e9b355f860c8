"""MJCF from a fosmc joint-tree robot, and the regularisation that MuJoCo needs.

A :class:`~fosmc.robots.URDFRobot` or :class:`~fosmc.robots.DHRobot` is a tree
of revolute joints (:mod:`fosmc.robots.urdf`): joint i is placed at ``R0_i``,
``p0_i`` in its parent's joint frame, turns about ``axis_i``, and carries a body
of mass ``mass_i`` with centre of mass ``com_i`` and inertia ``inertia_i``
(about the centre of mass) in its own frame, and a rotor inertia
``armature_i``. :func:`to_mjcf` writes each joint as one MuJoCo ``<body>`` at
``pos = p0_i``, ``quat = R0_i``, holding one ``<joint type="hinge">`` at its
origin (so that the body frame is fosmc's joint frame), an ``<inertial>`` with
``fullinertia`` and the rotor inertia as the joint's ``armature``. Nothing else
is read: ``inertiafromgeom`` is off, and the geoms (capsules between the joint
origins, for pictures only) have no mass and no contacts.

Friction. Viscous friction B maps to the joint's ``damping``, which MuJoCo's
RK4 integrates explicitly as ``qfrc_passive = -B q̇``, the term fosmc adds to h.
Coulomb friction T_c sign(q̇) has no MJCF counterpart: MuJoCo's
``frictionloss`` is a soft constraint, not this law, and is written as 0;
:func:`fosmc.simulate` (engine="mujoco") applies T_c sign(q̇) itself, at every RK4 stage.

Regularisation. MuJoCo refuses a moving body whose mass or principal moments
are below ``mjMINVAL``, or whose principal moments I1 <= I2 <= I3 break the
triangle inequality I3 <= I1 + I2. Identified parameter sets (the PUMA 560 of
Corke & Armstrong-Hélouvry: link 1 is massless with principal moments (0, 0,
0.35) kg m²; link 3 breaks the triangle inequality by 7.5e-3 kg m², by 5.8e-3
with the wrist locked into it) are only dynamically equivalent to a real arm.
:func:`physical_arrays` changes such a body as little as this: a mass below
:data:`MASS_FLOOR` is raised to it (a point mass at the centre of mass), a
principal moment below :data:`INERTIA_FLOOR` is raised to it, and a triangle
deficit d = I3 - I1 - I2 > 0 is removed by adding d/2 to I1 and to I2 (the
principal axes kept; the body becomes a flat plate, which is physical). Mass,
centre of mass and so gravity are unchanged but for the floors, and the added
inertia ΔI is positive semidefinite with ‖ΔI‖ = d/2, so the change of the mass
matrix is ΔM = Σ J_ωᵀ ΔI J_ω ⪰ 0 with every entry at most Σ d/2 (the sum over
the bodies that changed). For PUMA link 1, which only turns about its
principal axis 3 and whose centre of mass lies on that axis, ΔM is exactly 0;
:func:`regularised_robot` gives the fosmc model of what MuJoCo simulates, so
that the effect on M is measured rather than assumed.
"""

from __future__ import annotations

import dataclasses
from xml.sax.saxutils import quoteattr

import numpy as np

from ..robots import DHRobot, Manipulator, URDFRobot

__all__ = [
    "INERTIA_FLOOR",
    "MASS_FLOOR",
    "BodyChange",
    "joint_names",
    "physical_arrays",
    "regularised_robot",
    "to_mjcf",
    "tree_arrays",
]

MASS_FLOOR = 1e-9  # kg: MuJoCo's mjMINVAL is 1e-15
INERTIA_FLOOR = 1e-9  # kg m²
_TREE_KEYS = ("parent", "R0", "p0", "axis", "mass", "com", "inertia", "armature")
_STICK = 0.03  # m, the radius of the picture's capsules


@dataclasses.dataclass(frozen=True)
class BodyChange:
    """How :func:`physical_arrays` changed one body.

    Attributes
    ----------
    joint : str
        The joint that moves the body.
    mass : tuple of float
        Mass before and after, kg.
    moments : tuple of tuple of float
        Principal moments (ascending) before and after, kg m².
    deficit : float
        I3 - I1 - I2 before, kg m² (> 0: the triangle inequality was broken).
    """

    joint: str
    mass: tuple[float, float]
    moments: tuple[tuple[float, ...], tuple[float, ...]]
    deficit: float

    def __str__(self) -> str:
        m0, m1 = self.mass
        f = lambda v: "(" + ", ".join(f"{x:.4g}" for x in v) + ")"  # noqa: E731
        parts = [f"mass {m0:.4g} -> {m1:.4g} kg"] if m1 != m0 else []
        parts.append(f"principal moments {f(self.moments[0])} -> {f(self.moments[1])} kg m²")
        if self.deficit > 0:
            parts.append(f"triangle deficit {self.deficit:.4g} kg m²")
        return f"{self.joint}: " + "; ".join(parts)


def tree_arrays(robot: Manipulator) -> dict[str, np.ndarray]:
    """The joint-tree arrays of a fosmc robot (see :mod:`fosmc.robots.urdf`), copied.

    Parameters
    ----------
    robot : URDFRobot or DHRobot
        A tree of revolute joints.

    Returns
    -------
    dict
        ``parent, R0, p0, axis, mass, com, inertia, armature``.

    Raises
    ------
    TypeError
        If ``robot`` is not a joint tree (the AKB :class:`~fosmc.robots.Puma560` is a
        closed-form model of lumped constants, with no links to write).
    """
    if isinstance(robot, URDFRobot):
        a = {"parent": robot.parent, "R0": robot.R0, "p0": robot.p0, "axis": robot.axis,
             "mass": robot.masses, "com": robot.coms, "inertia": robot.inertias,
             "armature": robot.armature}  # fmt: skip
    elif isinstance(robot, DHRobot):
        a = robot.tree_arrays()
    else:
        raise TypeError(
            f"a MuJoCo model needs the robot's links: a fosmc.robots.URDFRobot or DHRobot, got "
            f"{type(robot).__name__}"
            + (" (the AKB PUMA 560 is a closed form of lumped inertial constants, with no "
               "links; use robots.puma560_corke(3) or the shipped PUMA URDF)"
               if type(robot).__name__ == "Puma560" else "")
        )  # fmt: skip
    return {k: np.array(a[k], dtype=float) for k in _TREE_KEYS}


def joint_names(robot: Manipulator) -> list[str]:
    """The joint names of a tree robot: a URDFRobot's own, else ``joint1`` .. ``jointn``.

    Parameters
    ----------
    robot : Manipulator
        The arm.

    Returns
    -------
    list of str
    """
    names = getattr(robot, "joint_names", None)
    return list(names) if names is not None else [f"joint{i + 1}" for i in range(robot.n_dof)]


def _physical_inertia(inertia: np.ndarray) -> tuple[np.ndarray | None, tuple, float]:
    """(inertia or None if unchanged, principal moments after, deficit before) of one body."""
    lam, V = np.linalg.eigh(inertia)
    deficit = float(lam[2] - lam[0] - lam[1])
    new = np.maximum(lam, INERTIA_FLOOR)
    d = float(new[2] - new[0] - new[1])
    if d > 0:
        new[0] += d / 2
        new[1] += d / 2
        new[2] -= 1e-12 * d  # rounding: MuJoCo must see I3 <= I1 + I2
    if np.array_equal(new, lam):
        return None, tuple(lam), deficit
    out = V @ np.diag(new) @ V.T
    out = (out + out.T) / 2
    return out, tuple(np.linalg.eigvalsh(out)), deficit


def physical_arrays(
    arrays: dict[str, np.ndarray], names: list[str]
) -> tuple[dict[str, np.ndarray], list[BodyChange]]:
    """The tree arrays with every body made one that MuJoCo accepts (module docstring).

    Parameters
    ----------
    arrays : dict
        Tree arrays (:func:`tree_arrays`).
    names : list of str
        The joint names, for the report.

    Returns
    -------
    arrays : dict
        A copy; a body that needed no change is copied bit for bit.
    changes : list of BodyChange
        One entry per body that changed.
    """
    out = {k: np.array(v, dtype=float) for k, v in arrays.items()}
    changes = []
    for i, name in enumerate(names):
        m0 = float(out["mass"][i])
        lam0 = tuple(np.linalg.eigvalsh(out["inertia"][i]))
        inertia, lam1, deficit = _physical_inertia(out["inertia"][i])
        m1 = max(m0, MASS_FLOOR)
        if m1 != m0 or inertia is not None:
            changes.append(BodyChange(name, (m0, m1), (lam0, lam1), max(deficit, 0.0)))
            out["mass"][i] = m1
            if inertia is not None:
                out["inertia"][i] = inertia
    return out, changes


def regularised_robot(robot: Manipulator) -> tuple[URDFRobot, list[BodyChange]]:
    """The fosmc model of the arm that :func:`to_mjcf` writes, and what changed.

    Parameters
    ----------
    robot : URDFRobot or DHRobot
        The arm.

    Returns
    -------
    URDFRobot
        The same tree after :func:`physical_arrays`, with ``robot``'s gravity and
        friction; ``robot`` itself is unchanged.
    list of BodyChange
        Empty when nothing needed a change (then the two models are identical).
    """
    names = joint_names(robot)
    arrays, changes = physical_arrays(tree_arrays(robot), names)
    out = URDFRobot(arrays, robot.gravity_vector, names, getattr(robot, "name", "robot"),
                    robot.viscous, robot.coulomb)  # fmt: skip
    return out, changes


def _f(v: object) -> str:
    """Numbers as MJCF text, with every digit of a float64 (repr round-trips)."""
    return " ".join(repr(float(x)) for x in np.ravel(v))


def _quat(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(R)
    i = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if i == 0:
        w = np.sqrt(1.0 + tr) / 2
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
             (R[1, 0] - R[0, 1]) / (4 * w)]  # fmt: skip
    else:
        a = i - 1
        b, c = (a + 1) % 3, (a + 2) % 3
        s = np.sqrt(1.0 + R[a, a] - R[b, b] - R[c, c]) * 2
        q = [0.0] * 4
        q[0] = (R[c, b] - R[b, c]) / s
        q[1 + a] = s / 4
        q[1 + b] = (R[a, b] + R[b, a]) / s
        q[1 + c] = (R[a, c] + R[c, a]) / s
    q = np.asarray(q)
    return q / np.linalg.norm(q)


def to_mjcf(robot: Manipulator, *, dt: float = 1e-4, model_name: str | None = None) -> str:
    """MJCF text of a fosmc tree robot, regularised for MuJoCo (see the module docstring).

    Parameters
    ----------
    robot : URDFRobot or DHRobot
        The arm; its parameters must be finite (checked by the robot).
    dt : float, default 1e-4
        The ``timestep`` written in ``<option>``, s (:func:`fosmc.simulate` (engine="mujoco")
        sets its own).
    model_name : str, optional
        The ``<mujoco model=...>`` name; default the robot's name.

    Returns
    -------
    str
        A complete MJCF document: RK4, fosmc's gravity, contacts and constraints
        off, one body and hinge per joint, named as the robot's joints.

    Raises
    ------
    TypeError
        If ``robot`` is not a joint tree (:func:`tree_arrays`).
    """
    names = joint_names(robot)
    a, changes = physical_arrays(tree_arrays(robot), names)
    n = robot.n_dof
    kids: dict[int, list[int]] = {i: [] for i in range(-1, n)}
    for i in range(n):
        kids[int(a["parent"][i])].append(i)
    damping = np.asarray(robot.viscous, dtype=float)

    def body(i: int, ind: str) -> list[str]:
        J = a["inertia"][i]
        full = (J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2])
        lines = [
            f'{ind}<body name={quoteattr("link_" + names[i])} pos="{_f(a["p0"][i])}" '
            f'quat="{_f(_quat(a["R0"][i]))}">',
            f'{ind}  <joint name={quoteattr(names[i])} type="hinge" axis="{_f(a["axis"][i])}" '
            f'armature="{_f(a["armature"][i])}" damping="{_f(damping[i])}" frictionloss="0" '
            'limited="false"/>',
            f'{ind}  <inertial pos="{_f(a["com"][i])}" mass="{_f(a["mass"][i])}" '
            f'fullinertia="{_f(full)}"/>',
            f'{ind}  <geom type="sphere" size="{1.5 * _STICK}" class="picture"/>',
        ]
        for k in kids[i]:
            if np.linalg.norm(a["p0"][k]) > 1e-6:
                lines.append(f'{ind}  <geom type="capsule" fromto="0 0 0 {_f(a["p0"][k])}" '
                             f'size="{_STICK}" class="picture"/>')  # fmt: skip
            lines += body(k, ind + "  ")
        if not kids[i] and np.linalg.norm(a["com"][i]) > 1e-6:
            lines.append(f'{ind}  <geom type="capsule" fromto="0 0 0 {_f(2 * a["com"][i])}" '
                         f'size="{_STICK}" class="picture"/>')  # fmt: skip
        return [*lines, f"{ind}</body>"]

    title = model_name if model_name is not None else str(getattr(robot, "name", "robot"))
    note = "; ".join(str(c) for c in changes) or "none"
    worldbody = [line for k in kids[-1] for line in body(k, "    ")]
    return "\n".join([
        f"<mujoco model={quoteattr(title)}>",
        "  <!-- written by fosmc.mujoco.to_mjcf. Regularised bodies: "
        + note.replace("--", "- -") + ". Coulomb friction (fosmc's T_c sign(qd)) is not in "
        "this file: fosmc.simulate (engine mujoco) applies it. -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{_f(dt)}" integrator="RK4" gravity="{_f(robot.gravity_vector)}">',
        '    <flag contact="disable" constraint="disable" actuation="disable" '
        'autoreset="disable"/>',
        "  </option>",
        '  <default><default class="picture"><geom contype="0" conaffinity="0" group="1" '
        'rgba="0.55 0.6 0.7 1"/></default></default>',
        '  <visual><headlight ambient="0.4 0.4 0.4" diffuse="0.7 0.7 0.7"/></visual>',
        '  <asset><texture type="skybox" builtin="gradient" rgb1="0.45 0.5 0.6" '
        'rgb2="0.1 0.1 0.12" width="64" height="64"/></asset>',
        "  <worldbody>",
        '    <light pos="0 0 3" dir="0 0 -1" directional="true"/>',

        *worldbody,
        "  </worldbody>",
        "</mujoco>",
        "",
    ])  # fmt: skip
