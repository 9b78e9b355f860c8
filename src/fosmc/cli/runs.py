"""``fosmc soe``, ``simulate``, ``compare`` and ``bounds``: one operator, run or table."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import fractional as fr
from ..simulation import ENGINES

# Bytes per sample of the check of ``fosmc soe`` (the signal, the output, the full-memory
# reference and its FFT workspace): measured 200 B (a peak of 349 MB at 1e6 samples, 150 MB of
# it the imports), rounded up.
SOE_BYTES_PER_SAMPLE = 256


def _cmd_soe(args: argparse.Namespace) -> int:
    from ..sim.memory import format_bytes, memory_limit

    op = fr.StreamingOperator(args.order, args.dt, "soe", horizon=args.horizon, tol=args.tol)
    n = round(args.horizon / args.dt)
    limit, source = memory_limit()
    if n * SOE_BYTES_PER_SAMPLE > limit:  # refused before anything is allocated
        raise ValueError(f"--horizon {args.horizon:g} s at --dt {args.dt:g} s is {n:.3g} steps, "
                         f"whose check against the full-memory operator needs about "
                         f"{format_bytes(n * SOE_BYTES_PER_SAMPLE)}, more than the "
                         f"{format_bytes(limit)} one run may take ({source}); shorten the "
                         "horizon or raise --dt")  # fmt: skip
    t = np.arange(n) * args.dt
    x = np.sin(2 * np.pi * t / 10.0) + 0.5  # a period-10 s test signal, like the paper's q_d
    op.run(x[:2])  # load or compile the kernel, then start over
    op.reset()
    t0 = time.perf_counter()
    y = op.run(x)
    elapsed = time.perf_counter() - t0
    if op.order > 0:
        ref = fr.derivative(x, args.dt, op.order, "l1")
    elif op.order < 0:
        ref = fr.derivative(x, args.dt, op.order, "trapezoid")
    else:
        ref = x
    err = float(np.max(np.abs(y - ref)) / np.max(np.abs(ref)))
    print(f"order {op.order:g}, dt {args.dt:g} s, horizon {args.horizon:g} s, tol {args.tol:g}")
    print(f"exponentials P      : {op.n_terms}")
    print(f"state (float64)     : {op.memory}")
    print(f"steps               : {n}")
    print(f"time per step       : {elapsed / max(n, 1) * 1e9:.1f} ns (compiled, one channel)")
    print(f"max rel. difference : {err:.2e} against full-memory {'L1' if op.order > 0 else 'PI'}")
    return 0


def _load_robot(spec: str):
    """A URDF file, or one of the examples puma560, ur5, panda."""
    from ..robots import URDFRobot
    from ..robots.urdf import example_urdf

    path = example_urdf(spec) if spec in ("puma560", "ur5", "panda") else spec
    return URDFRobot.from_urdf(path)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .. import control, metrics, robots, scenarios
    from .._io import atomic_save_path, atomic_savefig, check_output_file
    from ..simulation import simulate

    if args.robot and args.scenario is not None:
        raise ValueError("--scenario does not apply with --robot: a URDF arm tracks a joint "
                         "sinusoid, not one of the paper's cases")  # fmt: skip
    mj = _mujoco_for(args)
    # the output paths are checked before the run, not after it
    plot = save = None
    if args.plot:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = tuple(sorted(f".{k}" for k in FigureCanvasBase.get_supported_filetypes()))
        plot = check_output_file(args.plot, "--plot", kinds)
    if args.save:
        p = Path(args.save)
        save = check_output_file(p if p.suffix == ".npz" else p.with_suffix(p.suffix + ".npz"),
                                 "--save")  # fmt: skip
    video = check_output_file(args.video, "--video", mj.VIDEO_FORMATS) if args.video else None
    if args.gains:
        from ..experiments.tune import gains_from_toml

        name, gains = gains_from_toml(args.gains)
        if args.controller is not None and args.controller != name:
            raise ValueError(f"--controller {args.controller} does not apply with --gains "
                             f"{args.gains}, which is for {name}")  # fmt: skip
        ctrl = control.get(name).paper().replace(**gains)
    else:
        ctrl = control.get(args.controller or "AFoFxNTSM").paper()
    if args.robot:
        robot = _load_robot(args.robot)
        sc = scenarios.joint_sinusoid(robot.n_dof, horizon=args.horizon)
    else:
        robot = robots.Puma560()
        sc = scenarios.paper_case(2 if args.scenario is None else args.scenario, args.horizon)
    res = simulate(robot, ctrl, sc, dt=args.dt, control_dt=args.control_dt, engine=args.engine)
    fmt = lambda a: "  ".join(f"{v:.4g}" for v in np.atleast_1d(a))  # noqa: E731
    label = robot.name if args.robot else "the AKB PUMA 560"
    which = f"{ctrl.name} (gains from {args.gains})" if args.gains else f"{ctrl.name} (.paper())"
    print(f"{which} on {label}, {sc.name}, horizon {args.horizon:g} s, "
          f"dt {args.dt:g} s, control_dt {args.control_dt:g} s")  # fmt: skip
    if "mujoco" in res.settings:  # what that engine did to the model
        mjs = res.settings["mujoco"]
        print(f"engine                   : MuJoCo {mjs['version']} (RK4 at dt; fosmc's "
              "runtime step every control_dt)")  # fmt: skip
        for change in mjs["regularised"]:
            print(f"regularised for MuJoCo   : {change}")
    print(f"RMS error (rad)          : {fmt(metrics.rms(res))}")
    print(f"settling |e| < 1e-2 (s)  : {fmt(metrics.settling_time(res, 1e-2))}")
    print(f"peak |tau| (N m)         : {fmt(metrics.peak_torque(res))}")
    print(f"chattering (N m/s)       : {fmt(metrics.chattering(res))}")
    print(f"control effort (N^2m^2 s): {metrics.control_effort(res):.4g}")
    if res.adaptive.size and np.any(res.adaptive):
        print(f"final estimates          : {fmt(res.adaptive[-1])}")
    if save is not None:
        print(f"saved {atomic_save_path(save, res.save)}")
    if plot is not None:
        import matplotlib.pyplot as plt

        from ..plots import plot_result

        fig = plot_result(res)
        atomic_savefig(fig, plot, dpi=120)
        plt.close(fig)
        print(f"wrote {plot}")
    if video is not None:
        print(f"wrote {atomic_save_path(video, lambda p: mj.render(robot, res, p))}")
    return 0


def _mujoco_for(args: argparse.Namespace):
    """``fosmc.mujoco`` if ``--engine mujoco`` or ``--video`` asks for it, else None."""
    if args.engine == "fosmc" and not args.video:
        return None
    what = "--engine mujoco" if args.engine == "mujoco" else "--video"
    if not args.robot:
        raise ValueError(f"{what} needs --robot (a URDF file, or puma560, ur5, panda): the "
                         "default plant, the AKB PUMA 560, is a closed form of lumped inertial "
                         "constants, with no links for MuJoCo")  # fmt: skip
    from .. import mujoco as mj  # MissingExtraError (a RuntimeError) without the extra

    return mj


def _cmd_compare(args: argparse.Namespace) -> int:
    from .._io import check_output_dir
    from ..experiments.compare import compare, to_markdown, write_comparison

    def progress(name: str) -> None:
        if not args.quiet:
            print(f"  running {name} ...", file=sys.stderr, flush=True)

    check_output_dir(args.out, "--out")  # before the run, not after it
    case = 2 if args.scenario is None else args.scenario
    robot, overrides, name = None, None, None
    where = f"Case {case}, AKB PUMA 560"
    if args.robot:
        robot = _load_robot(args.robot)
        if robot.n_dof != 3 and args.scenario is not None:
            raise ValueError(f"--scenario does not apply with --robot {args.robot}: an arm of "
                             f"{robot.n_dof} joints tracks a joint sinusoid, not one of the "
                             "paper's cases")  # fmt: skip
        where = (f"Case {case}, {robot.name}" if robot.n_dof == 3
                 else f"{robot.name} ({robot.n_dof} joints), joint sinusoid")  # fmt: skip
        if robot.n_dof != 3:
            stem = Path(args.robot).stem  # "ur5", or the URDF file's name
            name = "".join(c if c.isalnum() else "_" for c in stem).strip("_") or "robot"
        # ATDENTSM's tuned M̄ is for the PUMA; elsewhere use half the smallest diagonal inertia
        m = float(np.min(np.diag(robot.mass_matrix(np.zeros(robot.n_dof))))) / 2
        overrides = {"ATDENTSM": {"mbar": (m,)}}
    rows, results = compare(case, horizon=args.horizon, dt=args.dt,
                            control_dt=args.control_dt, progress=progress, robot=robot,
                            overrides=overrides)  # fmt: skip
    print(
        f"{where}, horizon {args.horizon:g} s, dt {args.dt:g} s, "
        f"control_dt {args.control_dt:g} s; every controller at its .paper() gains\n"
    )
    print(to_markdown(rows))
    for p in write_comparison(rows, results, args.out, case, name=name, title=where):
        print(f"wrote {p}")
    return 0


def _cmd_bounds(args: argparse.Namespace) -> int:
    from .. import control, theory

    ctrl = control.get(args.controller).paper()
    if not hasattr(ctrl, "zeta1"):
        raise ValueError(f"{args.controller} has no fixed-time bound (use FoFxNTSM or AFoFxNTSM)")
    b = theory.settling_time_bound(ctrl, xi_ratio=args.xi_ratio)
    print(f"{ctrl.name} at its .paper() gains (Ξ/V3 = {args.xi_ratio:g} in eq. 45):")
    print(f"T1  (18), sliding phase   : {b.T1:.6g} s")
    print(f"T2  (30), reaching phase  : {b.T2:.6g} s")
    print(f"Ts1 (31) = T1 + T2        : {b.Ts1:.6g} s")
    print(f"T3  (45), adaptive reach. : {b.T3:.6g} s")
    print(f"Ts2 (46), as printed      : {b.Ts2:.6g} s (its T1 terms: {b.T1_as_in_46:.6g} s)")
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Add the subcommands of this module to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fosmc`` parser's subparsers.
    """
    s = sub.add_parser("soe", help="fit and check a bounded-memory fractional operator")
    s.add_argument("order", type=float, help="order in [-1, 1]; negative is an integral")
    s.add_argument("--dt", type=float, default=1e-4, help="step, s (default 1e-4)")
    s.add_argument("--horizon", type=float, default=20.0, help="horizon, s (default 20)")
    s.add_argument("--tol", type=float, default=1e-8, help="kernel tolerance (default 1e-8)")
    s.set_defaults(func=_cmd_soe)
    m = sub.add_parser("simulate", help="run one closed loop on the AKB PUMA 560")
    m.add_argument("--controller", help="a registered controller (default AFoFxNTSM)")
    m.add_argument("--scenario", type=int, choices=(1, 2), help="paper case (default 2); not "
                   "with --robot")  # fmt: skip
    m.add_argument("--robot", metavar="URDF", help="a URDF file (or puma560, ur5, panda); "
                   "it then tracks a joint sinusoid")  # fmt: skip
    m.add_argument("--dt", type=float, default=1e-4, help="plant step, s (default 1e-4)")
    m.add_argument("--control-dt", type=float, default=1e-3, help="control period, s")
    m.add_argument("--horizon", type=float, default=20.0, help="horizon, s (default 20)")
    m.add_argument("--plot", metavar="FILE", help="write a figure of the run (PNG, SVG, PDF)")
    m.add_argument("--save", metavar="FILE", help="save the result (.npz)")
    m.add_argument("--gains", metavar="FILE", help="controller and gains from a TOML file "
                   "(e.g. the best_gains.toml of fosmc tune)")  # fmt: skip
    m.add_argument("--engine", choices=tuple(ENGINES), default="fosmc",
                   help="who integrates the arm: fosmc's compiled loop (default) or MuJoCo "
                   "(needs --robot and fosmc[mujoco])")  # fmt: skip
    m.add_argument("--video", metavar="FILE", help="write a video of the run (.gif, or .mp4 "
                   "with ffmpeg), rendered off screen by MuJoCo; needs --robot")  # fmt: skip
    m.set_defaults(func=_cmd_simulate)
    c = sub.add_parser("compare", help="every controller on the same case, one table")
    c.add_argument("--scenario", type=int, choices=(1, 2), help="paper case (default 2); not "
                   "with a --robot of other than 3 joints")  # fmt: skip
    c.add_argument("--out", default="fosmc-compare", help="output folder")
    c.add_argument("--horizon", type=float, default=20.0, help="horizon, s (default 20)")
    c.add_argument("--dt", type=float, default=1e-4, help="plant step, s (default 1e-4)")
    c.add_argument("--control-dt", type=float, default=1e-3, help="control period, s")
    c.add_argument("--quiet", action="store_true", help="no progress lines")
    c.add_argument("--robot", metavar="URDF", help="a URDF file (or puma560, ur5, panda)")
    c.set_defaults(func=_cmd_compare)
    b = sub.add_parser("bounds", help="the paper's fixed-time settling bounds")
    b.add_argument("--controller", default="AFoFxNTSM", help="FoFxNTSM or AFoFxNTSM")
    b.add_argument("--xi-ratio", type=float, default=0.0, help="Ξ/V3 of eq. (45), in [0, 1)")
    b.set_defaults(func=_cmd_bounds)
