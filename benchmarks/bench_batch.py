"""The batch engine against fosmc.simulate: run-steps per second per core, memory, SIMD.

Run:  python benchmarks/bench_batch.py [--quick] [--horizon H] [--B 64] [--repeat 3] [--cold]

Case 2 with AFoFxNTSM on the AKB PUMA, dt = control_dt = 1e-4 (the run of
``bench_closed_loop.py``), over ``--horizon`` seconds (default 2 s; 20 s is
the study's run, ten times longer for the same ratio). In one process,
alternating, ``--repeat`` times:

- ``fosmc.simulate`` of one run (its full trace, as today);
- ``fosmc.simulate_batch`` of B runs (gains δ4 spread over the batch, metrics
  only) on one thread: run-steps per second per core, and its ratio to the
  single run's, in wall and in CPU time; then on every core, for the aggregate.

Then the memory of a B = 1024 metrics-only batch (tracemalloc's peak over the
call, which counts NumPy's arrays; it does not grow with the horizon), whether
LLVM vectorised the batch loop (packed AVX instructions in ``run_batch``'s
assembly, against the single-run loop's; ``--asm``), a prototype of the
plant's arithmetic with the batch innermost (``--lanes``), and with ``--cold``
the compile time of each loop in a fresh process with an empty loop cache.

Measured on the shared 2-core development machine (AMD EPYC, AVX-512), on
2026-12-21, load average 2.5-4: per-core ratio 0.99-1.31 over two runs of
six rounds at 2 s (medians 1.30 wall; 1.17 wall, 1.18 CPU time), 1.12-1.22
at 20 s, far from the 3x target: each run of a batch is still
one scalar loop (the only packed AVX work is within a run, the SOE memories),
and a perf profile of a batch puts about half the loop's time in libm's
sin, sincos, exp and log, which LLVM cannot vectorise without a vector math
library (``pip install icc_rt`` installs SVML, but PyPI's llvmlite 0.50 is not
built to use it: numba reports SVML not operational). The ratio comes from
the single run's full trace (29 MB at 20 s) that a metrics-only batch does not
write. B = 1024 metrics-only: 18 MiB. Cold compiles: simulate's loop 13.5 s,
the batch loop 29.1 s.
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
from fosmc.sim import cache
from fosmc.sim._batch_bind import BatchLayout, batch_loop_for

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
fosmc.simulate_batch(r, c, sc, dt=1e-4, control_dt=1e-4, t_w=0.005)
print(t2 - t1, time.perf_counter() - t2)
"""


def controllers(B: int) -> list:
    """B AFoFxNTSM controllers, δ4 spread over [40, 60]."""
    return [CTRL.replace(delta4=float(d)) for d in np.linspace(40.0, 60.0, B)]


def timed(f) -> tuple[float, float]:
    """Wall and CPU seconds of ``f()`` (CPU: this process's, all its threads)."""
    t, c = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - t, time.process_time() - c


def speed(B: int, horizon: float, repeat: int) -> None:
    sc = scenarios.paper_case(2, horizon)
    steps = round(horizon / DT)
    ctrls = controllers(B)
    threads = len(os.sched_getaffinity(0))

    def single():
        fosmc.simulate(ROBOT, CTRL, sc, dt=DT, control_dt=DT)

    def batch(k: int):
        return lambda: fosmc.simulate_batch(ROBOT, ctrls, sc, dt=DT, control_dt=DT,
                                            t_w=min(1.0, horizon / 2), threads=k)  # fmt: skip

    single(), batch(1)()  # compile or load both
    print(f"Case 2, AFoFxNTSM, AKB PUMA, {horizon:g} s at dt = control_dt = 1e-4 "
          f"({steps} steps a run), B = {B}")  # fmt: skip
    print("| repeat | simulate, wall / CPU (s/run) | batch 1 thread, wall / CPU (s/run) | "
          f"per-core ratio, wall / CPU | batch {threads} threads, wall (s/run) |")  # fmt: skip
    print("|---|---|---|---|---|")
    walls, cpus = [], []
    for r in range(repeat):
        w1, c1 = timed(single)
        wb, cb = (x / B for x in timed(batch(1)))
        wt = timed(batch(threads))[0] / B
        walls.append(w1 / wb)
        cpus.append(c1 / cb)
        print(f"| {r + 1} | {w1:.4f} / {c1:.4f} | {wb:.4f} / {cb:.4f} | "
              f"{w1 / wb:.2f} / {c1 / cb:.2f} | {wt:.4f} |")  # fmt: skip
    print(f"per-core run-steps/s (CPU time): simulate {steps / c1:.3g}, batch {steps / cb:.3g}; "
          f"ratio median, wall {np.median(walls):.2f}, CPU {np.median(cpus):.2f} "
          "(target >= 3)")  # fmt: skip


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
    ymm = sum(1 for ln in lines if "%ymm" in ln)
    packed = sum(1 for ln in lines if re.search(r"\tv\w+pd\s", ln) and "%ymm" in ln)
    calls = sum(1 for ln in lines if re.match(r"\tcall", ln))  # libm's sin, cos, exp, log, ...
    return {"instructions": len(lines), "ymm": ymm, "packed double (ymm)": packed,
            "calls": calls}  # fmt: skip


def vectorised() -> None:
    """Packed AVX instructions in the compiled batch run and in the single-run loop.

    Run in a process with the loop cache off (numba does not inspect cached code).
    """
    sc = scenarios.paper_case(2, 0.01)
    fosmc.simulate(ROBOT, CTRL, sc, dt=DT, control_dt=DT)
    fosmc.simulate_batch(ROBOT, CTRL, sc, dt=DT, control_dt=DT, t_w=0.005)
    pk, ck = ROBOT.kernel(), CTRL.lower(3, DT, 0.01)
    kernels = (pk.forward_dynamics(), ck.law, pk.mass_bias, pk.mass_bias, sc.reference,
               sc.external)  # fmt: skip
    run = batch_loop_for(*kernels, BatchLayout(type(ck.gains), (1, 1, 1), (1, 1, 1)))
    for name, d in (("batch run_batch", run), ("single-run run_loop", cache.loop_for(*kernels))):
        sig = d.signatures[0]
        asm, llvm = d.inspect_asm(sig), d.inspect_llvm(sig)
        print(f"{name}: {_packed(asm)}, '<4 x double>' in its LLVM IR: "
              f"{llvm.count('<4 x double>')}")  # fmt: skip


def asm_in_child() -> None:
    env = {**os.environ, "FOSMC_CACHE_DIR": "off"}
    code = "import sys; sys.path.insert(0, %r); import bench_batch; bench_batch.vectorised()"
    out = subprocess.run([sys.executable, "-c", code % os.path.dirname(__file__)], env=env,
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    print(out.rstrip())


LANES = """
import json, sys, time
import llvmlite.binding as llvm
if sys.argv[1] == "scalar":
    llvm.set_option("", "-force-vector-width=1")  # the same code, not vectorised
import numpy as np
from numba import njit
from fosmc.robots import Puma560
from fosmc.robots._linalg import solve3_entries

FM = {"reassoc", "contract", "nsz"}


@njit(fastmath=FM, inline="always")
def entries(P, l, s2, c2, s3, c3, s23, c23):
    # the AKB inertia of fosmc.robots._puma560_akb.mass_matrix_entries, lane l of P (37, W)
    I1, I2, I3, I4, I5, I6 = P[0, l], P[1, l], P[2, l], P[3, l], P[4, l], P[5, l]
    I7, I8, I9, I10, I11 = P[6, l], P[7, l], P[8, l], P[9, l], P[10, l]
    I12, I13 = P[11, l], P[12, l]
    I15, I16, I18, I21, I22 = P[14, l], P[15, l], P[17, l], P[20, l], P[21, l]
    Im1, Im2, Im3 = P[23, l], P[24, l], P[25, l]
    a11 = (Im1 + I1 + I3 * c2 * c2 + I7 * s23 * s23 + I10 * s23 * c23 + I11 * s2 * c2
           + I21 * s23 * s23 + 2.0 * (I5 * c2 * s23 + I12 * c2 * c23 + I15 * s23 * s23
                                      + I16 * c2 * s23 + I22 * s23 * c23))
    a12 = I4 * s2 + I8 * c23 + I9 * c2 + I13 * s23 - I18 * c23
    a13 = I8 * c23 + I13 * s23 - I18 * c23
    a22 = Im2 + I2 + I6 + 2.0 * (I5 * s3 + I12 * c3 + I15 + I16 * s3)
    a23 = I5 * s3 + I6 + I12 * c3 + I16 * s3 + 2.0 * I15
    return a11, a12, a13, a22, a23, Im3 + I6 + 2.0 * I15


@njit(fastmath=FM, error_model="numpy", _nrt=False)
def lanes(P, T, F, OUT, reps):
    for r in range(reps):
        for l in range(T.shape[1]):  # the batch innermost
            s2, c2, s3, c3 = T[0, l], T[1, l], T[2, l], T[3, l]
            s23, c23 = s2 * c3 + c2 * s3, c2 * c3 - s2 * s3
            a11, a12, a13, a22, a23, a33 = entries(P, l, s2, c2, s3, c3, s23, c23)
            x0, x1, x2, ok = solve3_entries(a11, a12, a13, a22, a23, a33, F[0, l], F[1, l],
                                            F[2, l])
            OUT[0, l] += x0
            OUT[1, l] += x1
            OUT[2, l] += x2


W, reps = 64, 20000
P = np.ascontiguousarray(np.repeat(Puma560().kernel().params[:, None], W, axis=1))
rng = np.random.default_rng(0)
T, F, out = rng.normal(size=(4, W)), rng.normal(size=(3, W)), np.zeros((3, W))
lanes(P, T, F, out, 1)
t = time.perf_counter()
lanes(P, T, F, np.zeros((3, W)), reps)
ns = (time.perf_counter() - t) / reps / W * 1e9
ir = lanes.inspect_llvm(lanes.signatures[0])
print(json.dumps({"ns": ns, "v8": ir.count("<8 x double>"), "v4": ir.count("<4 x double>"),
                  "out": out.tolist()}))
"""


def lanes() -> None:
    """The AKB inertia and 3x3 solve on 64 lanes, batch innermost: vectorised and scalar.

    The same code twice, in two processes: once as LLVM vectorises it, once
    with LLVM's vector width forced to 1. The arithmetic of the plant in a
    structure-of-arrays layout (parameters (37, B), state (n, B), the batch
    the last, contiguous index), with the sines and cosines given.
    """
    runs = {}
    for mode in ("vector", "scalar"):
        out = subprocess.run([sys.executable, "-c", LANES, mode], capture_output=True, text=True,
                             check=True).stdout  # fmt: skip
        runs[mode] = __import__("json").loads(out.strip().splitlines()[-1])
    v, s = runs["vector"], runs["scalar"]
    print(f"AKB inertia + solve, 64 lanes: vectorised {v['ns']:.2f} ns a lane "
          f"(<8 x double>: {v['v8']}, <4 x double>: {v['v4']}), forced scalar {s['ns']:.2f} ns "
          f"(<8 x double>: {s['v8']}); {s['ns'] / v['ns']:.1f}x; the results bitwise equal: "
          f"{v['out'] == s['out']}")  # fmt: skip


def cold() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "FOSMC_CACHE_DIR": tmp}
        out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True,
                             text=True, check=True).stdout.split()  # fmt: skip
    print(f"cold compile (empty loop cache): simulate's loop {float(out[0]):.1f} s, "
          f"the batch loop {float(out[1]):.1f} s")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="0.2 s horizon, B = 16, 1 repeat")
    p.add_argument("--horizon", type=float, default=2.0)
    p.add_argument("--B", type=int, default=64)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--cold", action="store_true", help="also time the compiles, cold")
    p.add_argument("--asm", action="store_true", help="also count packed AVX instructions")
    p.add_argument("--lanes", action="store_true",
                   help="also time the plant's arithmetic with the batch innermost")  # fmt: skip
    a = p.parse_args()
    if a.quick:
        a.horizon, a.B, a.repeat = 0.2, 16, 1
    speed(a.B, a.horizon, a.repeat)
    memory(64 if a.quick else 1024)
    if a.asm:
        asm_in_child()
    if a.lanes:
        lanes()
    if a.cold:
        cold()


if __name__ == "__main__":
    main()
