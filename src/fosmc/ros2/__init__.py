"""fosmc's controllers on ROS 2 (the ``ros2`` extra: ``pip install 'fosmc[ros2]'``).

- :class:`ControllerNode` (``fosmc ros2 controller``) runs any registered
  controller on any fosmc robot: joint states in, effort commands out on
  ``/<controller_name>/commands``, as ros2_control's forward command controller
  takes them (:mod:`fosmc.ros2.controller`).
- :class:`PlantNode` (``fosmc ros2 plant``) is a simulated arm: fosmc's plant or
  MuJoCo, a drive model, ``joint_states`` and ``/clock`` (:mod:`fosmc.ros2.plant`).
- In lock-step the two over DDS give :func:`fosmc.simulate`'s run;
  :func:`run_demo` (``fosmc ros2 demo``) runs them and records the run.

Importing this package does not import rclpy: the nodes do, when made, and raise
:class:`~fosmc.MissingExtraError` naming the extra if it is not installed.
:func:`localhost_environment` keeps DDS on this host.
"""

from ._ros import init_context
from .control_loop import ControlLoop, Record
from .controller import ControllerNode
from .demo import run_demo
from .joints import BadMessage, JointMap, TrajectorySampler, default_joint_names
from .network import domain_id_for, is_localhost, localhost_environment
from .plant import PlantNode
from .plant_model import PlantModel

__all__ = [
    "BadMessage",
    "ControlLoop",
    "ControllerNode",
    "JointMap",
    "PlantModel",
    "PlantNode",
    "Record",
    "TrajectorySampler",
    "default_joint_names",
    "domain_id_for",
    "init_context",
    "is_localhost",
    "localhost_environment",
    "run_demo",
]
