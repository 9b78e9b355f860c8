"""The nodes' robot, controller and scenario, from the names their parameters hold."""

from __future__ import annotations

from pathlib import Path

__all__ = ["ROBOTS", "SCENARIOS", "load_controller", "load_robot", "load_scenario"]

ROBOTS = ("puma560", "puma560-urdf", "ur5", "panda", "two-link")
SCENARIOS = ("paper-case-1", "paper-case-2", "joint-sinusoid", "default")


def load_robot(spec: str):
    """A fosmc robot from its name or a URDF file.

    Parameters
    ----------
    spec : str
        ``"puma560"`` (the AKB PUMA 560 of the paper, 3 joints), ``"puma560-urdf"``
        (Corke's, as URDF), ``"ur5"``, ``"panda"`` (example-robot-data's URDF),
        ``"two-link"`` (a planar two-link arm), or the path of a ``.urdf`` file.

    Returns
    -------
    Manipulator
        The robot.
    """
    from .. import robots

    if spec == "puma560":
        return robots.Puma560()
    if spec == "two-link":
        return robots.TwoLinkPlanar()
    if spec in ("puma560-urdf", "ur5", "panda"):
        return robots.URDFRobot.from_urdf(robots.example_urdf(spec.split("-")[0]))
    if Path(spec).suffix.lower() == ".urdf":
        return robots.URDFRobot.from_urdf(spec)
    raise ValueError(f"robot must be one of {', '.join(ROBOTS)} or a .urdf file, got {spec!r}")


def load_controller(name: str = "", gains: str = ""):
    """A registered controller at its ``.paper()`` gains, or at the gains of a TOML file.

    Parameters
    ----------
    name : str
        A registered name (``fosmc.control.available()``); "" for the file's, or AFoFxNTSM.
    gains : str
        A gains file as ``fosmc simulate --gains`` reads (``[controller]`` ``name`` and
        ``[controller.gains]``, as ``fosmc tune`` writes); "" for the ``.paper()`` gains.

    Returns
    -------
    Controller
        The controller.
    """
    from .. import control

    if gains:
        from ..experiments.tune.config import gains_from_toml

        file_name, values = gains_from_toml(gains)
        if name and name != file_name:
            raise ValueError(f"controller {name} does not apply with gains {gains}, which is "
                             f"for {file_name}")  # fmt: skip
        return control.get(file_name).paper().replace(**values)
    return control.get(name or "AFoFxNTSM").paper()


def load_scenario(name: str, robot, horizon: float):
    """The scenario ``name`` for ``robot`` over ``horizon``.

    Parameters
    ----------
    name : str
        ``"paper-case-1"``, ``"paper-case-2"`` (3 joints), ``"joint-sinusoid"``, or
        ``"default"``: paper case 2 on the AKB PUMA 560, a joint sinusoid elsewhere.
    robot : Manipulator
        The robot.
    horizon : float
        s, > 0.

    Returns
    -------
    Scenario
        Reference, τ_f + τ_d, initial state and horizon.
    """
    from .. import robots, scenarios

    if name == "default":
        name = "paper-case-2" if isinstance(robot, robots.Puma560) else "joint-sinusoid"
    if name in ("paper-case-1", "paper-case-2"):
        if robot.n_dof != 3:
            raise ValueError(f"scenario {name} is for 3 joints; the robot has {robot.n_dof}")
        return scenarios.paper_case(int(name[-1]), horizon)
    if name == "joint-sinusoid":
        return scenarios.joint_sinusoid(robot.n_dof, horizon=horizon)
    raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}, got {name!r}")
