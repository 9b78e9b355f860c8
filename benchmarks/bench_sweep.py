"""Monte Carlo throughput: serial loop, local process pool, Dask LocalCluster.

Run:  python benchmarks/bench_sweep.py [--runs N] [--quick]

A Monte Carlo of AFoFxNTSM on Case 2 (10 s, dt = 1e-4, control_dt = 1e-3):
each run has every AKB constant off by up to ±20 %, the disturbance scaled by
0.5..1.5 and q(0) off by ±0.05 rad. All three executions run the same plan in
the same process tree; the pool and the cluster use every core. The serial
loop is measured on a subset and scaled per run. Parallel efficiency is the
speed-up over serial divided by the number of workers.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from fosmc.experiments.sweep.config import Sweep
from fosmc.experiments.sweep.study import run_sweep
from fosmc.experiments.sweep.tables import read_rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="40 runs of 2 s")
    args = ap.parse_args()
    n, horizon = (40, 2.0) if args.quick else (args.runs, 10.0)
    workers = os.cpu_count() or 1
    sw = Sweep(controller="AFoFxNTSM", runs=n, seed=0, perturbation=0.2, case=2,
               horizon=horizon, disturbance_scale=(0.5, 1.5), initial_error=0.05)  # fmt: skip
    n_serial = max(n // 10, 4)
    serial_sw = Sweep(**{**sw.__dict__, "runs": n_serial})
    root = Path(tempfile.mkdtemp(prefix="fosmc-bench-"))
    try:
        run_sweep(Sweep(**{**sw.__dict__, "runs": 2}), root / "warm", scheduler="serial")
        t0 = time.perf_counter()
        run_sweep(serial_sw, root / "serial", scheduler="serial")
        t_serial = (time.perf_counter() - t0) / n_serial * n
        t0 = time.perf_counter()
        run_sweep(sw, root / "pool", workers=workers, batch_size=8)
        t_pool = time.perf_counter() - t0
        t0 = time.perf_counter()
        run_sweep(sw, root / "dask", scheduler="local", workers=workers, batch_size=8)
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


if __name__ == "__main__":
    main()
