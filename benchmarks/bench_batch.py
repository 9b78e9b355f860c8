"""The batch engine against fosmc.simulate: run-steps per second per core, memory, SIMD.

Run:  python benchmarks/bench_batch.py [--quick] [--horizon H] [--B 64] [--repeat 3]
      [--asm] [--cold]

Case 2 with AFoFxNTSM on the AKB PUMA at dt = 1e-4 over ``--horizon``
seconds (default 2 s; the studies run 20 s, ten times longer for the same
ratio), at the studies' control period 1e-3 s (``fosmc reproduce``,
``fosmc realism``, the fair search) and at 1e-4 s (the run of
``bench_closed_loop.py``). In one process, alternating, ``--repeat`` times:

- ``fosmc.simulate`` of one run (its full trace, as the studies use it);
- ``fosmc.simulate_batch`` of B runs (gains δ4 spread over the batch,
  metrics only) on one thread, with the lane engine (``engine="lanes"``,
  the default where it applies) and one run at a time (``engine="runs"``):
  run-steps per second per core, as a ratio to the single run's, in wall
  and in CPU time; then the lane engine on every core, for the aggregate.

Then the memory of a B = 1024 metrics-only batch (tracemalloc's peak over the
call, which counts NumPy's arrays; it does not grow with the horizon); with
``--asm``, the packed AVX instructions of the lane engine's compiled loops
against the one-run-at-a-time batch loop's; with ``--cold``, the compile
time of each loop in a fresh process with an empty loop cache.

Measured on the shared 2-core development machine (AMD EPYC, AVX-512) on
2026-12-22: see docs/speed.md ("Many loops at once").
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

import fosmc
from fosmc import control, robots, scenarios
from fosmc.sim._batch_bind import BatchLayout, batch_loop_for
from fosmc.sim._batch_pack import law_arrays
from fosmc.sim._lane_batch import lane_twins
from fosmc.sim._lane_tick import tick_twins

ROBOT = robots.Puma560()
CTRL = control.AFoFxNTSM.paper()
DT = 1e-4

COLD = """
import time
t0 = time.perf_counter()
import fosmc
from fosmc import control, robots, scenarios
c, r, sc = control.AFoFxNTSM.paper(), robots.Puma560(), scenarios.paper_case(2, 0.01)
t1 = time.perf_counter()
fosmc.simulate(r, c, sc, dt=1e-4, control_dt=1e-4)
t2 = time.perf_counter()
fosmc.simulate_batch(r, c, sc, dt=1e-4, control_dt=1e-4, t_w=0.005, engine="runs")
t3 = time.perf_counter()
fosmc.simulate_batch(r, c, sc, dt=1e-4, control_dt=1e-4, t_w=0.005, engine="lanes")
print(t2 - t1, t3 - t2, time.perf_counter() - t3)
"""


def controllers(B: int) -> list:
    """B AFoFxNTSM controllers, δ4 spread over [40, 60]."""
    return [CTRL.replace(delta4=float(d)) for d in np.linspace(40.0, 60.0, B)]


def timed(f) -> tuple[float, float]:
    """Wall and CPU seconds of ``f()`` (CPU: this process's, all its threads)."""
    t, c = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - t, time.process_time() - c


def speed(B: int, horizon: float, repeat: int, cdt: float) -> list[float]:
    """Per-core ratios of the lane engine (CPU time) to ``fosmc.simulate``, one per repeat."""
    sc = scenarios.paper_case(2, horizon)
    steps = round(horizon / DT)
    ctrls = controllers(B)
    threads = len(os.sched_getaffinity(0))
    t_w = min(1.0, horizon / 2)

    def single():
        fosmc.simulate(ROBOT, CTRL, sc, dt=DT, control_dt=cdt)

    def batch(engine: str, k: int):
        return lambda: fosmc.simulate_batch(ROBOT, ctrls, sc, dt=DT, control_dt=cdt, t_w=t_w,
                                            threads=k, engine=engine)  # fmt: skip

    single(), batch("lanes", 1)(), batch("runs", 1)()  # compile or load each
    print(f"\nCase 2, AFoFxNTSM, AKB PUMA, {horizon:g} s at dt = 1e-4, control_dt = {cdt:g} "
          f"({steps} steps a run), B = {B}; times are s a run")  # fmt: skip
    print(
        "| repeat | simulate, wall / CPU | lanes 1 thread, wall / CPU | runs 1 thread, "
        f"wall / CPU | per-core ratio lanes, runs (CPU) | lanes {threads} threads, wall |"
    )
    print("|---|---|---|---|---|---|")
    ratios = []
    for r in range(repeat):
        w1, c1 = timed(single)
        wl, cl = (x / B for x in timed(batch("lanes", 1)))
        wr, cr = (x / B for x in timed(batch("runs", 1)))
        wt = timed(batch("lanes", threads))[0] / B
        ratios.append(c1 / cl)
        print(f"| {r + 1} | {w1:.4f} / {c1:.4f} | {wl:.4f} / {cl:.4f} | {wr:.4f} / {cr:.4f} | "
              f"{c1 / cl:.2f}, {c1 / cr:.2f} | {wt:.4f} |")  # fmt: skip
    print(f"lane engine per core over simulate (CPU time): median {np.median(ratios):.2f}, "
          f"range {min(ratios):.2f}-{max(ratios):.2f} (target >= 3)")  # fmt: skip
    return ratios


def memory(B: int) -> None:
    sc = scenarios.paper_case(2, 0.01)
    ctrls = controllers(B)
    fosmc.simulate_batch(ROBOT, ctrls[:2], sc, dt=DT, control_dt=DT, t_w=0.005)
    tracemalloc.start()
    fosmc.simulate_batch(ROBOT, ctrls, sc, dt=DT, control_dt=DT, t_w=0.005)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"B = {B} metrics only: peak {peak / 2**20:.1f} MiB allocated over the call "
          f"({peak / B / 1024:.1f} KiB a run; target <= 1 GiB)")  # fmt: skip


def _packed(asm: str) -> dict[str, int]:
    lines = [ln for ln in asm.splitlines() if ln.startswith("\t") and not ln.startswith("\t.")]
    packed = [ln for ln in lines if re.search(r"\tv\w+pd\s", ln)]
    return {"instructions": len(lines),
            "packed double, zmm (8 wide)": sum("%zmm" in ln for ln in packed),
            "packed double, ymm (4 wide)": sum("%ymm" in ln for ln in packed),
            "calls": sum(1 for ln in lines if re.match(r"\tcall", ln))}  # fmt: skip


def vectorised() -> None:
    """Packed AVX instructions in the lane engine and in the one-run-at-a-time batch loop.

    Run in a process with the loop cache off (numba does not inspect cached code).
    """
    sc = scenarios.paper_case(2, 0.01)
    for engine in ("lanes", "runs"):
        fosmc.simulate_batch(ROBOT, CTRL, sc, dt=DT, control_dt=1e-3, t_w=0.005, engine=engine)
    pk, ck = ROBOT.kernel(), CTRL.lower(3, 1e-3, 0.01)
    kernels = (pk.forward_dynamics(), ck.law, pk.mass_bias, pk.mass_bias, sc.reference,
               sc.external)  # fmt: skip
    layout = BatchLayout(type(ck.gains), (1, 1, 1), (1, 1, 1))
    C, LC, _ = law_arrays("ops.const", [ck.ops.const])
    twins = lane_twins(kernels, sc, 3) + tick_twins(ck.law, pk.mass_bias, layout, (C, LC), 3)
    lanes = batch_loop_for(*kernels, layout, twins, None)  # as simulate_batch binds it
    g = lanes.py_func.__globals__
    for name in ("accel_lanes", "rk4_lanes", "accumulate_lanes", "sense_lanes",
                 "nominal_lanes", "law_lanes", "actuate_lanes"):  # fmt: skip
        d = g[name]
        print(f"lane engine {name}: {_packed(d.inspect_asm(d.signatures[0]))}")
    run = batch_loop_for(*kernels, layout, None, None)
    print(f"one run at a time, run_batch: {_packed(run.inspect_asm(run.signatures[0]))}")


def asm_in_child() -> None:
    env = {**os.environ, "FOSMC_CACHE_DIR": "off"}
    code = "import sys; sys.path.insert(0, %r); import bench_batch; bench_batch.vectorised()"
    out = subprocess.run([sys.executable, "-c", code % os.path.dirname(__file__)], env=env,
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    print(out.rstrip())


def cold() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "FOSMC_CACHE_DIR": tmp}
        out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True,
                             text=True, check=True).stdout.split()  # fmt: skip
    print(f"cold compile (empty loop cache): simulate's loop {float(out[0]):.1f} s, "
          f"the one-run-at-a-time batch loop {float(out[1]):.1f} s, the lane engine "
          f"{float(out[2]):.1f} s")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="0.2 s horizon, B = 16, 1 repeat")
    p.add_argument("--horizon", type=float, default=2.0)
    p.add_argument("--B", type=int, default=64)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cold", action="store_true", help="also time the compiles, cold")
    p.add_argument("--asm", action="store_true", help="also count packed AVX instructions")
    a = p.parse_args()
    if a.quick:
        a.horizon, a.B, a.repeat = 0.2, 16, 1
    for cdt in (1e-3, 1e-4):
        speed(a.B, a.horizon, a.repeat, cdt)
    memory(64 if a.quick else 1024)
    if a.asm:
        asm_in_child()
    if a.cold:
        cold()


if __name__ == "__main__":
    main()
