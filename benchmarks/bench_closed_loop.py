"""Closed-loop speed: fosmc's compiled loop against a plain Python/NumPy loop.

Run:  python benchmarks/bench_closed_loop.py [--quick] [--against REV]

Case 2 with AFoFxNTSM, dt = control_dt = 1e-4. The compiled loop runs 20 s
(2e5 RK4 steps); its cold time, in a fresh process, includes compiling the
loop (an empty loop cache) or loading it (the loop cache of the first run).
The Python loop is the same controller as a user would write it today: NumPy
for the law, Pinocchio (C++) for M, h and the plant's forward dynamics,
fosmc's streaming operators called from Python for the fractional terms. It
runs a shorter horizon, and its time is scaled per step. Both use the Corke
3-DOF PUMA, so that Pinocchio can model the plant.

``--against REV`` times instead the warm loop of this checkout against that
of git revision REV (extracted with ``git archive``), in alternating fresh
processes, each with its own loop cache: the "no slower" check of a refactor.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import fosmc
from _against import alternate
from fosmc import control, fractional, robots, scenarios
from fosmc.robots.pinocchio_bridge import to_pinocchio

COLD = """
import time; t0 = time.perf_counter()
import fosmc
from fosmc import control, robots, scenarios
fosmc.simulate(robots.{robot}, control.AFoFxNTSM.paper(), scenarios.paper_case(2, 20.0),
               dt=1e-4, control_dt=1e-4)
print(time.perf_counter() - t0)
"""


def python_loop(horizon: float) -> float:
    """AFoFxNTSM with NumPy + Pinocchio, one Python iteration per step; returns seconds."""
    import pinocchio as pin

    robot = robots.puma560_corke(3)
    model, data = to_pinocchio(robot)
    c = control.AFoFxNTSM.paper()
    sc = scenarios.paper_case(2, horizon)
    dt = 1e-4
    ops = [
        fractional.StreamingOperator(o, dt, "soe", horizon=horizon, channels=3)
        for o in (c.alpha - 1, c.alpha, c.alpha1)
    ]
    q, qd = sc.q0.copy(), sc.qd0.copy()
    lhat = np.zeros(3)
    qr, qdr, qddr = np.empty(3), np.empty(3), np.empty(3)
    ext = np.empty(3)

    def sig(x, p):
        return np.abs(x) ** p * np.sign(x)

    def accel(t, q, qd, tau):
        sc.external(t, q, qd, sc.external_params, ext)
        return pin.aba(model, data, q, qd, tau + ext)

    t0 = time.perf_counter()
    for k in range(round(horizon / dt)):
        t = k * dt
        sc.reference(t, sc.reference_params, qr, qdr, qddr)
        e, ed = q - qr, qd - qdr
        s = ed + c.delta1 * sig(e, c.beta1) + c.delta2 * sig(e, c.beta2) + c.delta3 * ops[0].step(e)
        ae = np.maximum(np.abs(e), c.guard)
        K = c.beta1 * ae ** (c.beta1 - 1)
        bound = lhat[0] + lhat[1] * np.linalg.norm(q) + lhat[2] * (qd @ qd)
        brk = (c.delta1 * K + c.delta2 * c.beta2 * np.abs(e) ** (c.beta2 - 1)) * ed
        brk += c.delta3 * ops[1].step(e) + bound * np.sign(s)
        brk += c.delta4 * sig(s, c.zeta1) + c.delta5 * sig(s, c.zeta2)
        brk += c.delta6 * ops[2].step(np.sign(s))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.rnea(model, data, q, qd, np.zeros(3))
        tau = h + M @ (qddr - brk)
        ns = np.linalg.norm(s)
        if ns > c.omega:
            lhat += (
                dt
                * np.array([c.gamma1, c.gamma2, c.gamma3])
                * ns
                * np.array([1.0, np.linalg.norm(q), qd @ qd])
            )
        k1 = (qd, accel(t, q, qd, tau))
        k2 = (qd + dt / 2 * k1[1], accel(t + dt / 2, q + dt / 2 * k1[0], qd + dt / 2 * k1[1], tau))
        k3 = (qd + dt / 2 * k2[1], accel(t + dt / 2, q + dt / 2 * k2[0], qd + dt / 2 * k2[1], tau))
        k4 = (qd + dt * k3[1], accel(t + dt, q + dt * k3[0], qd + dt * k3[1], tau))
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return time.perf_counter() - t0


def warm(robot, repeat: int = 3) -> float:
    sc = scenarios.paper_case(2, 20.0)
    c = control.AFoFxNTSM.paper()
    fosmc.simulate(robot, c, sc.replace(horizon=0.01), dt=1e-4, control_dt=1e-4)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fosmc.simulate(robot, c, sc, dt=1e-4, control_dt=1e-4)
        best = min(best, time.perf_counter() - t0)
    return best


def cold(robot_expr: str) -> tuple[float, float]:
    """Seconds of a fresh process: with an empty loop cache, then with the cache it left.

    Numba's cache of the other kernels is whatever this checkout has (warm, after
    :func:`warm`), so the first figure is the loop's own compile time.
    """
    times = []
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "FOSMC_CACHE_DIR": cache}
        for _ in range(2):
            out = subprocess.run(
                [sys.executable, "-c", COLD.format(robot=robot_expr)],
                capture_output=True, text=True, check=True, env=env,
            )  # fmt: skip
            times.append(float(out.stdout.strip().splitlines()[-1]))
    return times[0], times[1]


WARM = """
import time, numpy as np, fosmc
from fosmc import control, robots, scenarios
c, sc, r = control.AFoFxNTSM.paper(), scenarios.paper_case(2, 20.0), robots.Puma560()
fosmc.simulate(r, c, sc.replace(horizon=0.01), dt=1e-4, control_dt=1e-4)
best = np.inf
for _ in range({repeat}):
    t0 = time.perf_counter()
    fosmc.simulate(r, c, sc, dt=1e-4, control_dt=1e-4)
    best = min(best, time.perf_counter() - t0)
print(best)
"""


def against(rev: str, rounds: int, repeat: int) -> None:
    """Warm loop time of this checkout and of git revision ``rev``, alternated."""
    times = alternate(rev, WARM.format(repeat=repeat), rounds)
    print(
        f"\n### Warm loop, Case 2, AFoFxNTSM, AKB PUMA, 20 s at dt = control_dt = 1e-4 "
        f"(best of {repeat}, {rounds} alternating rounds)\n"
    )
    print("| code | best (s) | median of rounds (s) |")
    print("|---|---|---|")
    for name, ts in times.items():
        print(f"| {name} | {min(ts):.3f} | {float(np.median(ts)):.3f} |")
    a, b = (min(ts) for ts in times.values())
    print(f"\nratio this checkout / {rev}: {a / b:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter Python-loop horizon")
    ap.add_argument("--against", metavar="REV", help="time the loop against git revision REV")
    args = ap.parse_args()
    if args.against:
        against(args.against, rounds=2 if args.quick else 4, repeat=3 if args.quick else 7)
        return
    py_h = 0.05 if args.quick else 0.5
    python_loop(0.002)  # compiles fosmc's stream_step (if not cached) outside the timing
    t_py = python_loop(py_h) * 20.0 / py_h  # scaled to 20 s
    rows = [
        ("fosmc compiled, AKB PUMA", warm(robots.Puma560()), *cold("Puma560()")),
        ("fosmc compiled, Corke PUMA 3-DOF", warm(robots.puma560_corke(3)),
         *cold("puma560_corke(3)")),
    ]  # fmt: skip
    print("\n### Case 2, AFoFxNTSM, 20 s at dt = control_dt = 1e-4 (2e5 RK4 steps)\n")
    print("Cold: a fresh process (imports, loading or compiling, the run), first with an")
    print("empty loop cache (FOSMC_CACHE_DIR), then with the cache that run left.\n")
    print("| implementation | warm (s) | cold, compiling the loop (s) | cold, loop cached (s) "
          "| speed-up vs Python loop |")  # fmt: skip
    print("|---|---|---|---|---|")
    for name, tw, tc, tl in rows:
        print(f"| {name} | {tw:.3f} | {tc:.2f} | {tl:.2f} | {t_py / tw:.0f}x |")
    print(f"| Python/NumPy + Pinocchio, Corke PUMA 3-DOF (from {py_h:g} s, scaled) "
          f"| {t_py:.1f} | - | - | 1x |")  # fmt: skip
    ur5 = robots.URDFRobot.from_urdf(robots.example_urdf("ur5"))
    sc = scenarios.joint_sinusoid(6, horizon=10.0)
    print("\n### UR5 from URDF (6-DOF), AFoFxNTSM, 10 s of a joint sinusoid at dt = 1e-4\n")
    print("| control_dt | warm (s) |")
    print("|---|---|")
    for cdt in (1e-3, 1e-4):
        c = control.AFoFxNTSM.paper()
        fosmc.simulate(ur5, c, sc.replace(horizon=0.01), dt=1e-4, control_dt=cdt)
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            fosmc.simulate(ur5, c, sc, dt=1e-4, control_dt=cdt)
            best = min(best, time.perf_counter() - t0)
        print(f"| {cdt:g} | {best:.3f} |")


if __name__ == "__main__":
    main()
