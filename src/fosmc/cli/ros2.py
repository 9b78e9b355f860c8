"""``fosmc ros2 controller|plant|demo``: fosmc's controllers as ROS 2 nodes (fosmc[ros2]).

Each option sets the initial value of the node's ROS 2 parameter of the same
name (``--control-dt`` is ``control_dt``); ``--ros-args -p name:=value ...`` at
the end overrides them, as for any ROS 2 node. ``--mode lockstep`` runs on the
plant's simulated time (the controller with ``use_sim_time``), ``--mode wall``
on the wall clock. Ctrl-C stops a node cleanly (status 0).
"""

from __future__ import annotations

import argparse
import signal

_COMMON = ("robot", "scenario", "horizon", "controller_name", "command_topic",
           "joint_states_topic")  # fmt: skip


def _params(args: argparse.Namespace, names: tuple[str, ...]) -> dict:
    out = {k: getattr(args, k) for k in names if getattr(args, k, None) is not None}
    if getattr(args, "limits", None) is not None:
        out["limits"] = [float(x) for x in args.limits]
    return out


def _run(make, args: argparse.Namespace) -> int:
    """Make the node in a fresh context, spin it, shut down; rclpy errors as one line."""
    from ..ros2 import init_context

    cli_args = ["--ros-args", *args.ros_args] if args.ros_args else None
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)  # SIGTERM as Ctrl-C
    ctx = init_context()
    try:
        try:
            node = make(ctx, cli_args)
        except Exception as exc:
            if type(exc).__module__.startswith("rclpy"):  # a bad parameter, topic name, ...
                raise ValueError(f"{type(exc).__name__}: {exc}") from None
            raise
        node.spin()
    except KeyboardInterrupt:  # before the node spun
        pass
    finally:
        ctx.try_shutdown()
        signal.signal(signal.SIGTERM, previous)
    return 0


def _cmd_controller(args: argparse.Namespace) -> int:
    from ..ros2 import ControllerNode

    p = _params(args, (*_COMMON, "controller", "gains", "reference", "rate", "trigger",
                       "stale_timeout", "on_stale", "executor", "stop_at_horizon", "record",
                       "timing_record", "trajectory_topic"))  # fmt: skip
    p["use_sim_time"] = args.mode == "lockstep"
    for k in ("record", "timing_record", "gains"):
        if k in p:
            p[k] = str(p[k])
    return _run(lambda ctx, cli: ControllerNode(ctx, p, cli), args)


def _cmd_plant(args: argparse.Namespace) -> int:
    from ..ros2 import PlantNode

    p = _params(args, (*_COMMON, "engine", "dt", "control_dt", "sensor_velocity",
                       "sensor_cutoff", "seed", "resend", "record"))  # fmt: skip
    p["lockstep"] = args.mode == "lockstep"
    if args.sensor_resolution is not None:
        p["sensor_resolution"] = [float(x) for x in args.sensor_resolution]
    if args.noise is not None:
        p["noise"] = [float(x) for x in args.noise]
    if args.hold_at_horizon:
        p["stop_at_horizon"] = False
    return _run(lambda ctx, cli: PlantNode(ctx, p, cli), args)


def _cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np

    from .. import metrics
    from .._io import check_output_file
    from ..ros2 import run_demo

    out = check_output_file(args.out, "--out")
    plot = check_output_file(args.plot, "--plot") if args.plot else None
    res = run_demo(out, robot=args.robot, controller=args.controller, horizon=args.horizon,
                   control_dt=args.control_dt, dt=args.dt, mode=args.mode,
                   domain_id=args.domain_id, limits=args.limits)  # fmt: skip
    fmt = lambda a: "  ".join(f"{v:.4g}" for v in np.atleast_1d(a))  # noqa: E731
    print(f"{args.controller} on {args.robot} over ROS 2 ({args.mode}), {len(res.time)} "
          f"control periods to t = {res.time[-1]:.6g} s")  # fmt: skip
    print(f"RMS error (rad)   : {fmt(metrics.rms(res))}")
    print(f"peak |tau| (N m)  : {fmt(metrics.peak_torque(res))}")
    print(f"saved {out}")
    if plot is not None:
        import matplotlib.pyplot as plt

        from .._io import atomic_savefig
        from ..plots import plot_result

        fig = plot_result(res)
        atomic_savefig(fig, plot, dpi=120)
        plt.close(fig)
        print(f"wrote {plot}")
    return 0


def _common(s: argparse.ArgumentParser, horizon: float = 20.0) -> None:
    s.add_argument("--robot", help="puma560 (default), puma560-urdf, ur5, panda, two-link or "
                   "a .urdf file")  # fmt: skip
    s.add_argument("--scenario", help="paper-case-1, paper-case-2, joint-sinusoid or default "
                   "(paper case 2 on the PUMA, a joint sinusoid elsewhere)")  # fmt: skip
    s.add_argument("--horizon", type=float, help=f"the run's length, s (default {horizon:g})")
    s.add_argument(
        "--mode",
        choices=("lockstep", "wall"),
        default="lockstep",
        help="simulated time in lock-step (default), or the wall clock",
    )
    s.add_argument("--limits", nargs="+", metavar="N_M", help="torque limit, N m: one for "
                   "all joints or one each (default none)")  # fmt: skip
    s.add_argument("--controller-name", help="commands on /<name>/commands (default "
                   "effort_controller)")  # fmt: skip
    s.add_argument("--command-topic", help="the command topic, if not that")
    s.add_argument("--joint-states-topic", help="default joint_states")
    s.add_argument("--ros-args", nargs=argparse.REMAINDER, metavar="ARG",
                   help="ROS arguments, e.g. --ros-args -p rate:=500.0 (last)")  # fmt: skip


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Add ``fosmc ros2`` and its subcommands to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fosmc`` parser's subparsers.
    """
    r = sub.add_parser("ros2", help="fosmc's controllers as ROS 2 nodes (fosmc[ros2])",
                       description=__doc__.split("\n\n", 1)[1])  # fmt: skip
    rs = r.add_subparsers(dest="ros2_command", required=True)
    c = rs.add_parser("controller", help="a controller node: joint_states in, efforts out")
    _common(c)
    c.add_argument("--controller", help="a registered controller (default AFoFxNTSM)")
    c.add_argument("--gains", metavar="FILE", help="controller and gains from a TOML file "
                   "(e.g. the best_gains.toml of fosmc tune)")  # fmt: skip
    c.add_argument("--reference", choices=("scenario", "trajectory"), help="the scenario's "
                   "q_d(t) (default), or a JointTrajectory on --trajectory-topic")  # fmt: skip
    c.add_argument("--trajectory-topic", help="default joint_trajectory")
    c.add_argument("--rate", type=float, help="control rate, Hz (default 1000)")
    c.add_argument("--trigger", choices=("state", "timer"), help="one period per new joint "
                   "state (default in lockstep) or per timer tick (default on the wall "
                   "clock)")  # fmt: skip
    c.add_argument("--stale-timeout", type=float, help="s without a state before the safe "
                   "command (default 0.05)")  # fmt: skip
    c.add_argument("--on-stale", choices=("zero", "hold"), help="the safe command: zero "
                   "torque (default) or the last torque held")  # fmt: skip
    c.add_argument("--executor", choices=("single", "events"), help="rclpy executor")
    c.add_argument(
        "--stop-at-horizon",
        action="store_true",
        default=None,
        help="stop after the state at the horizon",
    )
    c.add_argument("--record", metavar="FILE.npz", help="write the run (a SimulationResult)")
    c.add_argument("--timing-record", metavar="FILE.npz", help="write each period's timing")
    c.set_defaults(func=_cmd_controller)
    p = rs.add_parser("plant", help="a simulated arm node: efforts in, joint_states out")
    _common(p)
    p.add_argument("--engine", choices=("fosmc", "mujoco"), help="fosmc's RK4 (default) or "
                   "MuJoCo (fosmc[mujoco])")  # fmt: skip
    p.add_argument("--dt", type=float, help="integration step, s (default 1e-4)")
    p.add_argument("--control-dt", type=float, help="control period, s (default 1e-3)")
    p.add_argument("--sensor-resolution", nargs="+", metavar="RAD", help="encoder resolution")
    p.add_argument("--sensor-velocity", choices=("measured", "difference"))
    p.add_argument("--sensor-cutoff", type=float, help="velocity filter cutoff, Hz")
    p.add_argument("--noise", nargs=2, metavar=("SIGMA_Q", "SIGMA_QD"))
    p.add_argument("--seed", type=int)
    p.add_argument("--resend", type=float, help="lock-step: s before a state is sent again")
    p.add_argument("--hold-at-horizon", action="store_true", help="keep running at the horizon")
    p.add_argument("--record", metavar="FILE.npz", help="write the true trajectory")
    p.set_defaults(func=_cmd_plant)
    d = rs.add_parser("demo", help="both nodes over DDS on this host, recorded")
    d.add_argument("--robot", default="puma560")
    d.add_argument("--controller", default="AFoFxNTSM")
    d.add_argument("--horizon", type=float, default=2.0, help="s (default 2)")
    d.add_argument("--dt", type=float, default=1e-4)
    d.add_argument("--control-dt", type=float, default=1e-3)
    d.add_argument("--mode", choices=("lockstep", "wall"), default="lockstep")
    d.add_argument("--limits", type=float, help="torque limit of both nodes, N m")
    d.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default one of this process)")
    d.add_argument("--out", default="ros2-demo.npz", help="the record (default ros2-demo.npz)")
    d.add_argument("--plot", metavar="FILE", help="write a figure of the run")
    d.set_defaults(func=_cmd_demo)
