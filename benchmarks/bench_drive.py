"""The real-drive search's generations: the batch engine against one fosmc.simulate a run.

Run:  python benchmarks/bench_drive.py [--quick] [--trials N]

One generation of ``fosmc drive tune`` is ``trials`` trials of one controller,
each on ``seeds`` Monte Carlo seeds, simulated together by
:func:`fosmc.experiments.drive.trial.simulate_trials` (the one-run-at-a-time batch
engine, metrics accumulated as it runs, no trace). Its peer, timed in the same
run, is the same runs one at a time by ``fosmc.simulate`` with the metrics taken
from each trace. Both compile first. The ratio is what the batch engine buys a
search; the absolute time, times the generations of a search, is what the
search costs on this machine (noisy: the machine is shared).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fosmc import metrics
from fosmc.experiments.drive import space, trial
from fosmc.simulation import simulate


def _params(name: str, n: int, rng: np.random.Generator) -> list[dict]:
    """``n`` trials near the start trial: each log-box gain times a factor in [0.5, 2]."""
    box = space.GAIN_SPACES[name]
    base = space.start_params(name)
    return [base | {k: base[k] * rng.uniform(0.5, 2.0) for k, b in box.items() if b.log}
            for _ in range(n)]  # fmt: skip


def _by_simulate(runs: list) -> list[float]:
    rms = []
    for r in runs:
        res = simulate(r.robot, r.controller, r.scenario, nominal=r.nominal, drive=r.drive,
                       dt=r.dt, control_dt=r.control_dt)  # fmt: skip
        rms.append(float(np.mean(metrics.rms(res, "steady"))))
    return rms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 trials of 2 seeds over 1.5 s")
    ap.add_argument("--trials", type=int, default=10)
    args = ap.parse_args()
    n, seeds, horizon = (2, 2, 1.5) if args.quick else (args.trials, 4, 10.0)
    st = trial.DriveSettings(horizon=horizon, seeds=seeds)
    print(f"\n### one generation of fosmc drive tune: {n} trials x {seeds} seeds, "
          f"{horizon:g} s, one thread\n")  # fmt: skip
    print("| controller | batch engine (s) | fosmc.simulate (s) | ratio | max RMS difference |")
    print("|---|---|---|---|---|")
    for name in ("AFoFxNTSM", "STA"):
        ps = _params(name, n, np.random.default_rng(0))
        runs = [r for p in ps for r in trial.runs(name, p, st, trial.seeds_of(0, seeds))]
        trial.simulate_trials(runs[:1], 1, st.t_w)  # compile
        _by_simulate(runs[:1])
        t0 = time.perf_counter()
        rows = trial.simulate_trials(runs, seeds, st.t_w)
        t_batch = time.perf_counter() - t0
        t0 = time.perf_counter()
        rms = _by_simulate(runs)
        t_sim = time.perf_counter() - t0
        got = [s["rms_steady"] for r in rows for s in r["seeds"] if s["status"] == "ok"]
        diff = max((abs(a - b) / b for a, b in zip(got, rms, strict=False) if b > 0), default=0.0)
        print(f"| {name} | {t_batch:.2f} | {t_sim:.2f} | {t_sim / t_batch:.2f} x | {diff:.1e} |")


if __name__ == "__main__":
    main()
