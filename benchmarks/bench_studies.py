"""The studies on batches: fosmc realism by engine, in one process, timed in one run.

Run:  python benchmarks/bench_studies.py [--quick] [--seeds N]

A realism study of the paper's AFoFxNTSM and FoFxNTSM gains (Case 2) under the
conditions that the lane engine takes (the ideal arm, noise, ×10 noise, ±20 %
model error, a payload, the torque limits, a delay), with ``engine="simulate"``
(each run by ``fosmc.simulate``: the page's numbers) and ``engine="lanes"``
(a task's runs of one controller together on the vectorised lane engine), on
tasks of 16 runs, as a worker runs them (``runner.run_many``; no report, no
files). Each engine first runs a tiny study, so that its loops are compiled
before it is timed. Realism keeps each
run's full trace (its metrics read the error against q_d, the adaptive gains
over time and the time in saturation), which bounds the gain.
The rows of the two are compared: the largest relative difference of each
metric over the runs is printed (rounding, carried by the closed loop).
"""

from __future__ import annotations

import argparse
import math
import time
from operator import attrgetter

from fosmc.experiments.realism import runner
from fosmc.experiments.realism.study import RealismSettings
from fosmc.experiments.runs.runner import batches_of

CONDITIONS = ("ideal", "noise", "noise_x10", "model_20", "payload", "torque_100", "delay")
ENTRIES = ("case2/AFoFxNTSM/paper", "case2/FoFxNTSM/paper")


def _timed(st: RealismSettings, engine: str, batch: int) -> tuple[float, list[dict]]:
    """The study's runs, in tasks of ``batch`` runs of one controller, as a worker runs them."""
    conds, ents = st.selected_conditions(), st.selected_entries()
    specs = runner.plan(conds, ents, st.seeds, st.seed)
    entries = {e.key: e for e in ents}
    tasks = batches_of(specs, batch, attrgetter("entry"))
    t0 = time.perf_counter()
    rows = [r for task in tasks for r in runner.run_many(task, entries, st.horizon, st.dt,
                                                          st.t_w, engine=engine)]  # fmt: skip
    return time.perf_counter() - t0, sorted(rows, key=lambda r: r["index"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 s, 2 seeds")
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args()
    horizon, seeds = (2.0, 2) if args.quick else (10.0, args.seeds)
    kw = {"conditions": CONDITIONS, "entries": ENTRIES, "dt": 1e-4}
    times, rows = {}, {}
    for engine in ("simulate", "lanes"):
        _timed(RealismSettings.quick(**kw, horizon=0.2, t_w=0.1, seeds=1), engine, 16)  # compile
        times[engine], rows[engine] = _timed(
            RealismSettings.quick(**kw, horizon=horizon, seeds=seeds), engine, 16)  # fmt: skip
    n = len(rows["simulate"])
    print(f"\n### fosmc realism's runs, {n} of {horizon:g} s (dt = 1e-4 s), one process\n")
    print("| engine | wall time (s) | runs / s | against simulate |")
    print("|---|---|---|---|")
    for name, t in times.items():
        print(f"| {name} | {t:.1f} | {n / t:.2f} | {times['simulate'] / t:.2f}x |")
    worst: dict[str, float] = {}
    for a, b in zip(rows["simulate"], rows["lanes"], strict=True):
        assert a["status"] == b["status"], (a["index"], a["status"], b["status"])
        for k, v in a.items():
            if isinstance(v, float) and math.isfinite(v) and v != 0 and k != "seed":
                worst[k] = max(worst.get(k, 0.0), abs(b[k] - v) / abs(v))
    top = sorted(worst.items(), key=lambda kv: -kv[1])[:6]
    print("\nlargest relative differences, lanes against simulate: "
          + ", ".join(f"{k} {v:.1e}" for k, v in top))  # fmt: skip


if __name__ == "__main__":
    main()
