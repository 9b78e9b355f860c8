"""Tuning: it improves on the base gains (or says it did not), resumes, and writes its files."""

import tomllib

from fosmc.cli import main
from fosmc.experiments.runs import Executor
from fosmc.experiments.sweep import read_toml
from fosmc.experiments.tune import objective_value, read_config, tune

CFG = """
[controller]
name = "AFoFxNTSM"

[scenario]
case = 2
horizon = 1.0

[axes]
delta1 = { low = 1.0, high = 30.0, log = true }
delta5 = { low = 5.0, high = 200.0, log = true }

[tune]
trials = 6
seed = 3
"""


def test_tune_short_horizon(tmp_path):
    cfg = tmp_path / "t.toml"
    cfg.write_text(CFG)
    report = tune(cfg, tmp_path / "out")
    assert "6 trials" in report
    assert ("improved on the base gains" in report) or ("did NOT improve" in report)
    base = float(report.split("base gains : ")[1].split()[0])
    best = float(report.split("best objective              : ")[1].split()[0])
    assert ("did NOT" in report) == (best >= base)
    # resume: the same study continues to the new total
    report2 = tune(cfg, tmp_path / "out", trials=9)
    assert "9 trials" in report2
    gains = tomllib.loads((tmp_path / "out" / "best_gains.toml").read_text())
    assert gains["controller"]["name"] == "AFoFxNTSM"
    assert set(gains["controller"]["gains"]) == {"delta1", "delta5"}
    assert (tmp_path / "out" / "history.png").stat().st_size > 0
    # the snippet is accepted by fosmc simulate
    assert main(["simulate", "--gains", str(tmp_path / "out" / "best_gains.toml"),
                 "--horizon", "0.2"]) == 0  # fmt: skip


def _trials(folder):
    return (folder / "trials.csv").read_text()


def test_the_trials_depend_on_the_batch_not_on_who_scores_them(tmp_path):
    cfg = tmp_path / "t.toml"
    cfg.write_text(
        CFG.replace("horizon = 1.0", "horizon = 0.3").replace("trials = 6", "trials = 4")
    )
    tune(cfg, tmp_path / "one", batch=2)
    tune(cfg, tmp_path / "pool", batch=2, executor=Executor(workers=2))
    tune(cfg, tmp_path / "dask", batch=2, executor=Executor("local", workers=2))
    assert _trials(tmp_path / "pool") == _trials(tmp_path / "one")
    assert _trials(tmp_path / "dask") == _trials(tmp_path / "one")
    # each objective was told to its own trial: recompute the last one from its gains
    sw, opts = read_config(read_toml(cfg), str(cfg))
    last = _trials(tmp_path / "dask").splitlines()[-1].split(",")
    gains = dict(sw.gains) | {"delta1": float(last[2]), "delta5": float(last[3])}
    assert objective_value(sw, gains, opts["weights"]) == float(last[1])
