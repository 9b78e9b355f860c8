"""The MuJoCo model of a closed loop, from a fosmc robot, an ``MjModel``, an MJCF or a URDF.

:func:`load` takes any of the four and returns a :class:`Plant`: the
``MjModel`` set up for the loop (:func:`configure`) and the fosmc model of
exactly what it simulates.

- A fosmc robot (URDFRobot, DHRobot) is written as MJCF by
  :func:`fosmc.mujoco.mjcf.to_mjcf` (bodies regularised where MuJoCo needs
  it); the plant's fosmc model is :func:`~fosmc.mujoco.mjcf.regularised_robot`.
- An ``MjModel`` (copied, never changed) or an MJCF file is read by
  :func:`~fosmc.mujoco.convert.robot_from_model`.
- A URDF file is read by MuJoCo's own URDF parser, after its ``<visual>`` and
  ``<collision>`` elements are dropped (their meshes are not needed, and often
  not loadable: ``package://`` paths, COLLADA files); with no fosmc code in the
  way, the cross-check against :meth:`fosmc.robots.URDFRobot.from_urdf`
  (Pinocchio's reading) compares two readings of the file. A file MuJoCo
  refuses (the shipped PUMA 560: link 1 is massless) is reported with the way
  round it: load the fosmc robot of the file instead.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from .._validation import check_positive
from ..robots import Manipulator
from .convert import check_supported, robot_from_model
from .mjcf import BodyChange, regularised_robot, to_mjcf

__all__ = ["Plant", "configure", "load", "load_urdf"]

_BIT = mujoco.mjtDisableBit
_OFF = _BIT.mjDSBL_CONTACT | _BIT.mjDSBL_CONSTRAINT | _BIT.mjDSBL_ACTUATION | _BIT.mjDSBL_AUTORESET


@dataclasses.dataclass(frozen=True)
class Plant:
    """A MuJoCo model set up for a closed loop, and fosmc's model of it.

    Attributes
    ----------
    model : mujoco.MjModel
        Its own copy, with :func:`configure` applied.
    robot : URDFRobot
        The fosmc model of what ``model`` simulates (joints in MuJoCo's order);
        its Coulomb friction is applied by :func:`fosmc.simulate` (engine="mujoco").
    source : str
        What it was built from: ``"robot"``, ``"MjModel"``, ``"MJCF"`` or ``"URDF"``.
    changes : tuple of BodyChange
        The bodies regularised for MuJoCo (only from a fosmc robot), see
        :mod:`fosmc.mujoco.mjcf`.
    """

    model: mujoco.MjModel
    robot: Manipulator
    source: str
    changes: tuple[BodyChange, ...] = ()


@contextlib.contextmanager
def _compiling():
    """No user callbacks while MuJoCo compiles (its compiler calls them, and a Python one fails)."""
    saved = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_control())
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_control(None)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(saved[0])
        mujoco.set_mjcb_control(saved[1])


def configure(m: mujoco.MjModel, dt: float) -> None:
    """Set up ``m`` in place for fosmc's loop: RK4 at ``dt``, nothing but the rigid arm.

    RK4 (``mjINT_RK4``) with ``timestep = dt``; contacts, constraints (joint
    limits, equalities, dry friction) and actuators off, and no automatic reset
    on a bad state (the loop reports it, as :func:`fosmc.simulate` does);
    sleeping off; springs on (:func:`~fosmc.mujoco.convert.check_supported`
    leaves none), so that the passive-force callback runs.

    Parameters
    ----------
    m : mujoco.MjModel
        The model (changed).
    dt : float
        Plant step, s, > 0 and finite.
    """
    dt = check_positive("dt", dt)
    if not np.isfinite(dt):
        raise ValueError(f"dt must be finite, got {dt!r}")
    m.opt.timestep = dt
    m.opt.integrator = int(mujoco.mjtIntegrator.mjINT_RK4)
    m.opt.disableflags = (int(m.opt.disableflags) | int(_OFF)) & ~int(
        mujoco.mjtDisableBit.mjDSBL_SPRING
    )
    m.opt.enableflags = int(m.opt.enableflags) & ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def load_urdf(path: str | Path) -> mujoco.MjModel:
    """A URDF file read by MuJoCo's own parser, without its visual and collision geometry.

    Parameters
    ----------
    path : str or Path
        The URDF file.

    Returns
    -------
    mujoco.MjModel
        Fixed joints fused (MuJoCo's ``fusestatic``), inertias as in the file.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not XML, or MuJoCo refuses it (its message, and what to do).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{path}: malformed XML: {exc}") from None
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for el in root.findall("mujoco"):
        root.remove(el)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", {"fusestatic": "true", "inertiafromgeom": "false",
                                    "discardvisual": "true"})  # fmt: skip
    try:
        with _compiling():
            return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise ValueError(
            f"{path}: MuJoCo cannot load this URDF ({msg}). Its inertias may be an identified "
            "set that no rigid body has; build the model from fosmc's reading of the file "
            "instead, which makes them physical (see fosmc.mujoco.mjcf): "
            "fosmc.mujoco.load(robots.URDFRobot.from_urdf(path))"
        ) from None


def load(model: object, *, dt: float = 1e-4) -> Plant:
    """The :class:`Plant` of a fosmc robot, an ``MjModel``, or an MJCF or URDF path.

    Parameters
    ----------
    model : URDFRobot, DHRobot, mujoco.MjModel, str or Path
        A fosmc tree robot; a compiled model (copied); a file: ``.urdf`` is read
        by :func:`load_urdf`, any other by MuJoCo's MJCF loader.
    dt : float, default 1e-4
        Plant step, s (:func:`configure`).

    Returns
    -------
    Plant

    Raises
    ------
    TypeError
        If ``model`` is none of these (or a fosmc robot without links).
    FileNotFoundError
        If a path names no file.
    ValueError
        If MuJoCo refuses the file, or the model has what fosmc cannot describe
        (:func:`~fosmc.mujoco.convert.check_supported`).
    """
    changes: tuple[BodyChange, ...] = ()
    if isinstance(model, Manipulator):
        with _compiling():
            m = mujoco.MjModel.from_xml_string(to_mjcf(model, dt=dt))
        robot, ch = regularised_robot(model)
        changes, source = tuple(ch), "robot"
    elif isinstance(model, mujoco.MjModel):
        m, source = copy.deepcopy(model), "MjModel"
    elif isinstance(model, (str, Path)):
        path = Path(model)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        if path.suffix.lower() == ".urdf":
            m, source = load_urdf(path), "URDF"
        else:
            try:
                with _compiling():
                    m = mujoco.MjModel.from_xml_path(str(path))
            except ValueError as exc:
                raise ValueError(f"{path}: MuJoCo cannot load it: "
                                 f"{' '.join(str(exc).split())}") from None  # fmt: skip
            source = "MJCF"
    else:
        raise TypeError(f"model must be a fosmc robot, a mujoco.MjModel or the path of an MJCF "
                        f"or URDF file, got {type(model).__name__}")  # fmt: skip
    check_supported(m)
    if source != "robot":
        label = str(model) if source != "MjModel" else "MuJoCo model"
        robot = robot_from_model(m, name=label)
        flags = int(m.opt.disableflags)
        if flags & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY):
            robot = _replace(robot, gravity=np.zeros(3))
        if flags & int(mujoco.mjtDisableBit.mjDSBL_DAMPER):
            robot = _replace(robot, viscous=np.zeros(robot.n_dof))
    configure(m, dt)
    return Plant(m, robot, source, changes)


def _replace(robot, *, gravity=None, viscous=None):
    """A copy of a URDFRobot with another gravity or viscous friction."""
    arrays = {"parent": robot.parent, "R0": robot.R0, "p0": robot.p0, "axis": robot.axis,
              "mass": robot.masses, "com": robot.coms, "inertia": robot.inertias,
              "armature": robot.armature}  # fmt: skip
    g = robot.gravity_vector if gravity is None else gravity
    v = robot.viscous if viscous is None else viscous
    return type(robot)(arrays, g, robot.joint_names, robot.name, v, robot.coulomb)
