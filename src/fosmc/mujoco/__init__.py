"""fosmc's controllers in MuJoCo (the ``mujoco`` extra: ``pip install 'fosmc[mujoco]'``).

MuJoCo integrates the arm; fosmc's controller runs as a
:meth:`~fosmc.control.Controller.runtime`, one ``step`` per control period.

- :func:`load` builds the MuJoCo model (:class:`Plant`) of a fosmc robot, an
  ``MjModel``, or an MJCF or URDF file; :func:`to_mjcf` writes a fosmc robot as
  MJCF, regularising the bodies that MuJoCo refuses (:mod:`fosmc.mujoco.mjcf`);
  :func:`robot_from_model` is the fosmc model of an ``MjModel``.
- :func:`compare_dynamics` checks MuJoCo's M and h against fosmc's.
- :mod:`fosmc.mujoco.engine` runs a closed loop in MuJoCo:
  ``fosmc.simulate(..., engine="mujoco")``.
- :func:`render` writes a video of a result, off screen (:mod:`fosmc.mujoco.video`;
  with no display on Linux, importing this package sets ``MUJOCO_GL=egl`` unless
  it is set).

Importing :mod:`fosmc` does not import MuJoCo; importing this package does, and
raises :class:`~fosmc.MissingExtraError` naming the extra
if it is not installed.
"""

import os
import sys

from .._extras import require

if (sys.platform.startswith("linux") and "mujoco" not in sys.modules
        and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY")):  # fmt: skip
    os.environ.setdefault("MUJOCO_GL", "egl")  # off-screen rendering with no screen
mujoco = require("mujoco", "mujoco", "fosmc.mujoco")

from .convert import check_supported, robot_from_model  # noqa: E402
from .dynamics import DynamicsCheck, compare_dynamics, joint_order, mass_bias  # noqa: E402
from .mjcf import BodyChange, regularised_robot, to_mjcf  # noqa: E402
from .model import Plant, configure, load, load_urdf  # noqa: E402
from .video import FORMATS as VIDEO_FORMATS  # noqa: E402
from .video import render  # noqa: E402

__all__ = [
    "VIDEO_FORMATS",
    "BodyChange",
    "DynamicsCheck",
    "Plant",
    "check_supported",
    "compare_dynamics",
    "configure",
    "joint_order",
    "load",
    "load_urdf",
    "mass_bias",
    "regularised_robot",
    "render",
    "robot_from_model",
    "to_mjcf",
]
