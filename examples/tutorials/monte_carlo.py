"""A Monte Carlo sweep, on all local cores and on a Dask cluster, with the same results.

Run:  python examples/tutorials/monte_carlo.py [--quick] [--out DIR] [--scheduler tcp://HOST:PORT]

AFoFxNTSM on Case 2 with every inertial and gravity constant of the plant off
by up to ±20 %, τ_f and τ_d scaled by 0.5..1.5 and q(0) off by up to
±0.05 rad, at two fractional orders α (a grid axis); every run has its own
seed, so a run gives the same numbers wherever it runs. The sweep runs once
on a local process pool and once on a Dask cluster: a ``LocalCluster``
started here, or the cluster at ``--scheduler``. The same sweep is a TOML file
for ``fosmc sweep`` (``examples/montecarlo_case2.toml``). ``--quick`` (or
FOSMC_TUTORIAL_QUICK=1) runs 2 runs per α over 1 s instead of 20 over 10 s.
"""

from __future__ import annotations

import argparse

import numpy as np
from _options import parser

from fosmc.experiments.runs import Executor
from fosmc.experiments.sweep import Sweep, read_rows, run_sweep, summarize


def options() -> argparse.Namespace:
    ap = parser(__doc__)  # --quick and --out, as every tutorial (_options.py)
    ap.add_argument("--scheduler", help="a Dask scheduler's address (default: a LocalCluster)")
    return ap.parse_args()


def main() -> None:
    args = options()
    runs, horizon = (2, 1.0) if args.quick else (20, 10.0)
    sw = Sweep(
        controller="AFoFxNTSM",
        grid={"alpha": [0.7, 0.9]},  # a grid axis: every value, `runs` times each
        runs=runs,
        seed=1,
        robot="Puma560",
        perturbation=0.2,  # each plant constant scaled by U(0.8, 1.2)
        case=2,
        horizon=horizon,
        disturbance_scale=(0.5, 1.5),  # τ_d scaled by U(0.5, 1.5)
        initial_error=0.05,  # q(0) + U(-0.05, 0.05) per joint
    )
    print(f"{sw.n_runs} runs of {sw.controller}, {sw.horizon:g} s each")

    # 1. A process pool over the local cores. Each finished run is a file under runs/: run the
    # same call again after a crash or Ctrl-C and it resumes (restart=True starts over).
    local = run_sweep(sw, args.out / "sweep-local", restart=True, executor=Executor(workers=2))
    print("local pool:", local.relative_to(args.out))

    # 2. A Dask cluster. A LocalCluster stands for a real one here; pass its address, as you
    # would pass "tcp://host:8786" (the `dist` extra: dask[distributed]).
    if args.scheduler:
        dask = run_sweep(
            sw, args.out / "sweep-dask", restart=True, executor=Executor(scheduler=args.scheduler)
        )
    else:
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as cluster:
            dask = run_sweep(
                sw,
                args.out / "sweep-dask",
                restart=True,
                executor=Executor(scheduler=cluster.scheduler_address),
            )
    print("Dask cluster:", dask.relative_to(args.out))

    a, b = read_rows(args.out / "sweep-local"), read_rows(args.out / "sweep-dask")
    print(f"{len(a)} and {len(b)} runs; every number the same, run for run: {a == b}")
    print(summarize(a))
    for alpha in sw.grid["alpha"]:
        rms = [np.mean([r[f"rms.q{j}"] for j in (1, 2, 3)]) for r in a
               if r["gain.alpha"] == alpha and r["status"] == "ok"]  # fmt: skip
        print(f"alpha = {alpha}: RMS over the joints, mean {np.mean(rms):.4g} rad, worst "
              f"{np.max(rms):.4g} rad, over {len(rms)} runs")  # fmt: skip


if __name__ == "__main__":
    main()
