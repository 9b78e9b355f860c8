"""The robots and scenarios a sweep or a tune can name.

A robot is named by a key of :data:`ROBOTS` (a factory of its nominal
model), by one of the example URDFs (:data:`URDF_EXAMPLES`), or by the path
of a URDF file. A scenario is one of :data:`SCENARIOS`; when a file names
none, :func:`default_scenario` chooses it, here and nowhere else.
"""

from __future__ import annotations

from collections.abc import Callable

from ... import robots
from ...robots import Manipulator

__all__ = [
    "ROBOTS",
    "SCENARIOS",
    "URDF_EXAMPLES",
    "default_scenario",
    "make_robot",
    "with_friction",
]


def _puma560() -> Manipulator:
    return robots.Puma560()


def _puma560_corke() -> Manipulator:
    return robots.puma560_corke(3)


ROBOTS: dict[str, Callable[[], Manipulator]] = {
    "Puma560": _puma560,  # the paper's plant: Armstrong, Khatib & Burdick (1986), 3 joints
    "Puma560Corke": _puma560_corke,  # Corke & Armstrong-Hélouvry (1994), wrist locked
}
URDF_EXAMPLES = ("puma560", "ur5", "panda")
SCENARIOS = ("paper", "joint_sinusoid")


def make_robot(name: str) -> Manipulator:
    """The nominal model of the robot ``name`` (without friction).

    Parameters
    ----------
    name : str
        A key of :data:`ROBOTS`, one of :data:`URDF_EXAMPLES`, or a URDF file's path.

    Returns
    -------
    Manipulator
        A new model.

    Raises
    ------
    ImportError
        If a URDF is named and its optional dependency is missing.
    ValueError, OSError, TypeError
        If a URDF is named that cannot be loaded.
    """
    if name in ROBOTS:
        return ROBOTS[name]()
    path = robots.example_urdf(name) if name in URDF_EXAMPLES else name
    return robots.URDFRobot.from_urdf(path)


def with_friction(robot: Manipulator, viscous: object, coulomb: object) -> Manipulator:
    """A copy of ``robot`` with the joint friction of the true plant.

    Parameters
    ----------
    robot : Manipulator
        A model of :func:`make_robot` (AKB, DH or URDF).
    viscous, coulomb : sequence of float or None
        One value per joint; None or empty for none.

    Returns
    -------
    Manipulator
        ``robot`` itself if there is no friction, else a new model.
    """
    fr = {"viscous": list(viscous) or None if viscous is not None else None,
          "coulomb": list(coulomb) or None if coulomb is not None else None}  # fmt: skip
    if fr["viscous"] is None and fr["coulomb"] is None:
        return robot
    if isinstance(robot, robots.Puma560):
        return robots.Puma560(robot.inertia_constants, robot.motor_inertia, robot.gravity_terms,
                              **fr)  # fmt: skip
    if isinstance(robot, robots.DHRobot):
        return robots.DHRobot(robot.links, robot.gravity_vector, robot.name, **fr)
    if isinstance(robot, robots.URDFRobot):
        arrays = {"parent": robot.parent, "R0": robot.R0, "p0": robot.p0, "axis": robot.axis,
                  "mass": robot.masses, "com": robot.coms, "inertia": robot.inertias,
                  "armature": robot.armature}  # fmt: skip
        return robots.URDFRobot(arrays, robot.gravity_vector, robot.joint_names, robot.name, **fr)
    raise TypeError(f"cannot give friction to a {type(robot).__name__}")


def default_scenario(n_dof: int) -> str:
    """The scenario of a file that names none: the paper's case for the paper's 3-joint arm.

    The paper's case (its q(0), τ_f and τ_d) is defined for three joints: the
    AKB PUMA 560, and the PUMA's 3-joint Corke or URDF models. Any other arm
    tracks the joint sinusoid of :func:`fosmc.scenarios.joint_sinusoid`.

    Parameters
    ----------
    n_dof : int
        The robot's joints.

    Returns
    -------
    str
        ``"paper"`` or ``"joint_sinusoid"``.
    """
    return "paper" if n_dof == 3 else "joint_sinusoid"
