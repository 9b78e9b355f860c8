"""Monte Carlo throughput: serial loop, local process pool, Dask LocalCluster.

Run:  python benchmarks/bench_sweep.py [--runs N] [--quick] [--against REV [--rounds K]]

A Monte Carlo of AFoFxNTSM on Case 2 (10 s, dt = 1e-4, control_dt = 1e-3):
each run has every AKB constant off by up to ±20 %, the disturbance scaled by
0.5..1.5 and q(0) off by ±0.05 rad. All three executions run the same plan in
the same process tree; the pool and the cluster use every core. The serial
loop is measured on a subset and scaled per run. Parallel efficiency is the
speed-up over serial divided by the number of workers.

A second table times one process's loop over the same runs with each engine of
:func:`fosmc.sim.many.simulate_many` (the sweep's ``engine``): "simulate" (each
run by ``fosmc.simulate``, the default) and "auto" (a task of 64 runs on the
vectorised lane engine), in the same run, after each has compiled.

``--against REV`` times the process-pool sweep of this checkout against git
revision REV (``git archive``), in fresh processes with their own loop caches,
alternated for ``--rounds`` rounds, and prints the ratio (the machine is shared:
only a ratio of one run means anything).
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from _against import alternate
from fosmc.experiments.runs import Executor
from fosmc.experiments.sweep import Sweep, read_rows, run_sweep

# A pool sweep in a fresh process, for --against: either revision's API (run_sweep took
# scheduler=, workers= and batch_size= before it took an Executor).
POOL = """
import os, sys, tempfile, time
try:
    from fosmc.experiments.sweep import Sweep, run_sweep
    from fosmc.experiments.runs import Executor
    kw = lambda **k: {{"executor": Executor(**k)}}
except ImportError:
    from fosmc.experiments.sweep import Sweep, run_sweep
    kw = lambda **k: k
sw = Sweep(controller="AFoFxNTSM", runs={n}, seed=0, perturbation=0.2, case=2, horizon={h},
           disturbance_scale=(0.5, 1.5), initial_error=0.05)
root = tempfile.mkdtemp()
run_sweep(Sweep(**{{**sw.__dict__, "runs": 2}}), root + "/warm", **kw(scheduler="serial"))
t0 = time.perf_counter()
run_sweep(sw, root + "/pool", **kw(workers=os.cpu_count() or 1, batch_size=8))
print(time.perf_counter() - t0)
"""


def against(rev: str, rounds: int, n: int, horizon: float) -> None:
    """Wall time of the pool sweep of this checkout and of ``rev``, alternated."""
    times = alternate(rev, POOL.format(n=n, h=horizon), rounds)
    print(f"\n### Pool sweep, {n} runs of Case 2 ({horizon:g} s), {rounds} alternating rounds\n")
    print("| code | best (s) | all rounds (s) |")
    print("|---|---|---|")
    for name, ts in times.items():
        print(f"| {name} | {min(ts):.2f} | {', '.join(f'{t:.2f}' for t in ts)} |")
    a, b = (min(ts) for ts in times.values())
    print(f"\nratio this checkout / {rev}: {a / b:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="40 runs of 2 s")
    ap.add_argument("--against", metavar="REV", help="time the pool sweep against revision REV")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds with --against")
    args = ap.parse_args()
    n, horizon = (40, 2.0) if args.quick else (args.runs, 10.0)
    if args.against:
        against(args.against, args.rounds, n, horizon)
        return
    workers = os.cpu_count() or 1
    sw = Sweep(controller="AFoFxNTSM", runs=n, seed=0, perturbation=0.2, case=2,
               horizon=horizon, disturbance_scale=(0.5, 1.5), initial_error=0.05)  # fmt: skip
    n_serial = max(n // 10, 4)
    serial_sw = Sweep(**{**sw.__dict__, "runs": n_serial})
    root = Path(tempfile.mkdtemp(prefix="fosmc-bench-"))
    try:
        run_sweep(Sweep(**{**sw.__dict__, "runs": 2}), root / "warm", executor=Executor("serial"))
        t0 = time.perf_counter()
        run_sweep(serial_sw, root / "serial", executor=Executor("serial"))
        t_serial = (time.perf_counter() - t0) / n_serial * n
        t0 = time.perf_counter()
        run_sweep(sw, root / "pool", executor=Executor(workers=workers, batch_size=8))
        t_pool = time.perf_counter() - t0
        t0 = time.perf_counter()
        run_sweep(sw, root / "dask", executor=Executor("local", workers=workers, batch_size=8))
        t_dask = time.perf_counter() - t0
        ok = sum(r["status"] == "ok" for r in read_rows(root / "pool"))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"\n### Monte Carlo, {n} runs of Case 2 ({horizon:g} s, dt = 1e-4), {workers} cores\n")
    print("| execution | wall time (s) | runs / s | speed-up | parallel efficiency |")
    print("|---|---|---|---|---|")
    for name, t in (("serial loop (scaled from "
                     f"{n_serial} runs)", t_serial), ("local process pool", t_pool),
                    ("Dask LocalCluster", t_dask)):  # fmt: skip
        su = t_serial / t
        eff = su / (1 if name.startswith("serial") else workers)
        print(f"| {name} | {t:.1f} | {n / t:.2f} | {su:.2f}x | {100 * eff:.0f} % |")
    print(f"\n{ok} of {n} runs finished ok (the others are recorded as diverged).")
    engines(sw, n_serial * 4)


def engines(sw: Sweep, n: int) -> None:
    """One process: the sweep's runs by each engine of simulate_many, timed in one run."""
    root = Path(tempfile.mkdtemp(prefix="fosmc-bench-"))
    times = {}
    try:
        for engine in ("simulate", "auto"):
            base = {**sw.__dict__, "runs": n, "engine": engine}
            run_sweep(Sweep(**{**base, "runs": 2}), root / f"warm-{engine}",
                      executor=Executor("serial"))  # fmt: skip
            t0 = time.perf_counter()
            run_sweep(Sweep(**base), root / engine, executor=Executor("serial", batch_size=64))
            times[engine] = time.perf_counter() - t0
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"\n### One process, {n} runs of Case 2 ({sw.horizon:g} s), by engine\n")
    print("| engine | wall time (s) | runs / s | against simulate |")
    print("|---|---|---|---|")
    for name, t in times.items():
        print(f"| {name} | {t:.1f} | {n / t:.2f} | {times['simulate'] / t:.2f}x |")


if __name__ == "__main__":
    main()
