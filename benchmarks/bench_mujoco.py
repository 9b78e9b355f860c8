"""The MuJoCo closed loop's cost per simulated second, against fosmc.simulate, in one run.

Run:  python benchmarks/bench_mujoco.py [--quick]

AFoFxNTSM at its .paper() gains, dt = 1e-4, control_dt = 1e-3, on the UR5
(joint sinusoid, no external forces: no passive-force callback) and on the
Corke 3-DOF PUMA (paper case 2: τ_f + τ_d evaluated at every RK4 stage by
MuJoCo's passive-force callback, a Python function). Both engines are warm
(compiled, models built) before they are timed; each time is the best of
``--repeat`` runs, divided by the simulated horizon. The MuJoCo loop's time
is split into MuJoCo's own ``mj_step`` (RK4: four forward passes a step) and
the rest (the Python loop, the runtime's step, the callback), by timing
``mj_step`` alone on the same model.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import mujoco
import numpy as np

import fosmc
import fosmc.mujoco as fm
from fosmc import control, robots, scenarios


def best(fn, repeat: int) -> float:
    """The best wall time of ``repeat`` calls of ``fn``, s."""
    out = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def mj_step_only(plant: fm.Plant, steps: int, repeat: int) -> float:
    """Seconds per ``mj_step`` of the plant's model, with no callback."""
    m = plant.model
    d = mujoco.MjData(m)

    def run():
        mujoco.mj_resetData(m, d)
        for _ in range(steps):
            mujoco.mj_step(m, d)

    return best(run, repeat) / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short horizons (a smoke run)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing (default 3)")
    args = ap.parse_args()
    horizon = 0.5 if args.quick else 5.0
    repeat = 1 if args.quick else args.repeat
    dt, control_dt = 1e-4, 1e-3
    ctrl = control.AFoFxNTSM.paper()
    cases = [("PUMA 560 (Corke, 3-DOF), paper case 2", robots.puma560_corke(3),
              scenarios.paper_case(2, horizon))]  # fmt: skip
    try:
        ur5 = robots.URDFRobot.from_urdf(robots.example_urdf("ur5"))
        cases.insert(0, ("UR5, joint sinusoid", ur5, scenarios.joint_sinusoid(6, horizon=horizon)))
    except (FileNotFoundError, ImportError) as exc:
        print(f"(no UR5: {exc})")
    print(f"MuJoCo {mujoco.__version__}, fosmc {fosmc.__version__}; {ctrl.name}, dt {dt:g} s, "
          f"control_dt {control_dt:g} s, horizon {horizon:g} s, best of {repeat}\n")  # fmt: skip
    print("| case | fosmc.simulate (s per sim. s) | engine='mujoco' (s per sim. s) | "
          "ratio | of which mj_step |")  # fmt: skip
    print("|---|---|---|---|---|")
    for label, robot, sc in cases:
        plant = fm.load(robot, dt=dt)
        warm = sc.replace(horizon=10 * control_dt)
        fosmc.simulate(robot, ctrl, warm, dt=dt, control_dt=control_dt)
        fosmc.simulate(plant, ctrl, warm, dt=dt, control_dt=control_dt, nominal=robot,
                       engine="mujoco")  # fmt: skip
        run_f = partial(fosmc.simulate, robot, ctrl, sc, dt=dt, control_dt=control_dt)
        run_m = partial(fosmc.simulate, plant, ctrl, sc, dt=dt, control_dt=control_dt,
                        nominal=robot, engine="mujoco")  # fmt: skip
        t_f = best(run_f, repeat) / horizon
        t_m = best(run_m, repeat) / horizon
        t_step = mj_step_only(plant, round(horizon / dt), repeat) / dt
        print(f"| {label} | {t_f:.3g} | {t_m:.3g} | {t_m / t_f:.2f} | {t_step:.3g} "
              f"({t_step / t_m:.0%}) |")  # fmt: skip


if __name__ == "__main__":
    main()
