"""Tuning: it improves on the base gains (or says it did not), resumes, and writes its files."""

import tomllib

from fosmc.cli import main
from fosmc.experiments.tune.search import tune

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
