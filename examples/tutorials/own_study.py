"""Write a study of your own: its runs, one pure run function, a report; the runner does the rest.

Run:  python examples/tutorials/own_study.py [--quick] [--out DIR] [--scheduler local]

A study in fosmc is data: a list of run specs (each with an index and its
seed), a pure function ``job(spec) -> row`` and a report built from the rows.
``fosmc.experiments.runs`` owns the rest, as for ``fosmc sweep`` and
``fosmc realism``: ``run_pending`` hands out the runs that have no valid run
file yet (this process, a process pool, or a Dask cluster with
``Executor("local")``), each worker commits each finished run as a hashed run
file, a rerun resumes, and ``publish`` writes the report into a staging folder
and renames it into place. Here: how SMC's start-up torque and settling time
grow with the initial error, on the AKB PUMA 560 (Case 1), with the
measurement noise drawn from each run's seed. ``--quick`` runs 4 runs of 1.5 s
instead of 12 of 3 s.
"""

from __future__ import annotations

import dataclasses
import json
from functools import partial
from pathlib import Path

from _options import parser

import fosmc
from fosmc import control, metrics, robots, scenarios
from fosmc.experiments.runs import Executor, digest, publish, run_pending, scan_runs


@dataclasses.dataclass(frozen=True)
class Spec:
    """One run: its index (the name of its run file), its seed and its initial error."""

    index: int
    seed: int
    error0: float


def job(spec: Spec, horizon: float) -> dict:
    """One run's row: pure (everything it draws comes from ``spec.seed``)."""
    sc = scenarios.paper_case(1, horizon)
    sc = sc.replace(q0=sc.reference_at([0.0])[0][0] - spec.error0)
    drive = fosmc.Drive(noise=(1e-5, 1e-4), seed=spec.seed)
    res = fosmc.simulate(robots.Puma560(), control.SMC.paper(), sc, drive=drive)
    return {"index": spec.index, "seed": spec.seed, "error0": spec.error0, "status": "ok",
            "peak_tau_startup": float(metrics.peak_torque(res, "startup").max()),
            "settling": float(metrics.settling_time(res, 1e-2).max())}  # fmt: skip


def report(rows: list[dict], folder: Path) -> None:
    """The study's numbers as JSON (what a page is rendered from), and a table."""
    (folder / "study.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = ["| ε(0) (rad) | seed | start-up peak τ (N m) | settling (s) |", "|---|---|---|---|"]
    lines += [f"| {r['error0']:g} | {r['seed']} | {r['peak_tau_startup']:.4g} | "
              f"{r['settling']:.3g} |" for r in rows]  # fmt: skip
    (folder / "study.md").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = parser(__doc__)  # --quick and --out, as every tutorial (_options.py)
    ap.add_argument("--scheduler", default=None, help="local: a Dask LocalCluster")
    args = ap.parse_args()
    n, horizon = (4, 1.5) if args.quick else (12, 3.0)
    specs = [Spec(i, 1000 + i, 0.05 * (i + 1)) for i in range(n)]
    runs, out = args.out / "own-study-runs", args.out / "own-study"
    fp = digest({"study": "smc-error0", "horizon": horizon, "n": n})

    # 1. run what is not done yet (a second call finds every run file and runs nothing)
    executor = Executor(args.scheduler, workers=2, batch_size=2)
    done = run_pending(partial(job, horizon=horizon), specs, runs, fp, executor)
    again = run_pending(partial(job, horizon=horizon), specs, runs, fp, executor)
    print(f"{done.executed} runs now, {again.executed} on the second call "
          f"({again.done_before} of {again.total} found done)")  # fmt: skip

    # 2. the rows are the run files, whatever ran them; the report is published whole
    good, _ = scan_runs(runs, specs, fp)
    rows = [good[i] for i in sorted(good)]
    publish(out, partial(report, rows), {"study": "smc-error0", "fingerprint": fp})
    print((out / "study.md").read_text(), end="")
    print("published:", ", ".join(sorted(p.name for p in out.iterdir())))
    worst = max(rows, key=lambda r: r["peak_tau_startup"])
    print(f"largest start-up torque: {worst['peak_tau_startup']:.4g} N m at ε(0) = "
          f"{worst['error0']:g} rad")  # fmt: skip


if __name__ == "__main__":
    main()
