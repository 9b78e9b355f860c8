"""Tune gains with Optuna, then check what the tuned gains cost.

Run:  python examples/tutorials/tuning.py [--quick] [--out DIR]

``fosmc.experiments.tune.search.tune`` (``fosmc tune FILE`` on the command line) reads
a sweep file with ``[axes]`` to search and a ``[tune]`` section, minimises a
weighted sum of mean RMS, chattering and effort on the nominal plant, scores
the base gains first, stores the study in ``OUT/tune.db`` (run it again to
continue) and writes ``best_gains.toml``, ``trials.csv`` and ``history.png``.
An objective that weighs only the RMS may buy its RMS with torque: the
script compares the peak torque too. For comparisons between controllers,
use the fair multi-objective search instead (``fosmc tune --fair``, see the
findings page). ``--quick`` (or FOSMC_TUTORIAL_QUICK=1) runs 4 trials over 1 s
instead of 30 over 5 s.
"""

from __future__ import annotations

import argparse
import os
import tomllib

import matplotlib

matplotlib.use("Agg")  # files only, no window

from _options import parser

import fosmc
from fosmc import control, metrics, robots, scenarios
from fosmc.experiments.tune import tune

CONFIG = """\
# Tune the reaching-law gains of AFoFxNTSM on Case 2 for RMS, with a small penalty on
# chattering (the layout of examples/tune_afofxntsm.toml).
[controller]
name = "AFoFxNTSM"

[scenario]
case = 2
horizon = {horizon}

[axes]
delta4 = {{ low = 5.0, high = 200.0, log = true }}
delta5 = {{ low = 5.0, high = 200.0, log = true }}
delta1 = {{ low = 1.0, high = 30.0, log = true }}

[tune]
trials = {trials}
weights = {{ rms = 1.0, chattering = 1e-6 }}
seed = 0
"""


def options() -> argparse.Namespace:
    ap = parser(__doc__)  # --quick and --out, as every tutorial (_options.py)
    return ap.parse_args()


def main() -> None:
    args = options()
    trials, horizon = (4, 1.0) if args.quick else (30, 5.0)
    args.out.mkdir(parents=True, exist_ok=True)
    config = args.out / "tune_afofxntsm.toml"
    config.write_text(CONFIG.format(horizon=horizon, trials=trials))

    out = args.out / "tune"
    report = tune(config, out, restart=True)  # the `tune` extra: Optuna
    print(report.replace(str(args.out) + os.sep, ""))

    gains = tomllib.loads((out / "best_gains.toml").read_text())["controller"]["gains"]
    tuned = control.AFoFxNTSM.paper().replace(**gains)  # the searched gains over .paper()
    robot, sc = robots.Puma560(), scenarios.paper_case(2, horizon=horizon)
    print(f"{'gains':>8} {'RMS (rad)':>10} {'peak |tau| (N m)':>17} {'chattering (N m/s)':>19}")
    for label, ctrl in (("paper", control.AFoFxNTSM.paper()), ("tuned", tuned)):
        res = fosmc.simulate(robot, ctrl, sc, dt=1e-4, control_dt=1e-3)
        print(f"{label:>8} {metrics.rms(res).mean():>10.4g} {metrics.peak_torque(res).max():>17.4g}"
              f" {metrics.chattering(res).mean():>19.4g}")  # fmt: skip


if __name__ == "__main__":
    main()
