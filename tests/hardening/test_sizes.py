"""Absurd sizes are refused up front, in one line, before any plan is built or file written."""

import time

import pytest

from fosmc.experiments.paper.fair import study as fair_study
from fosmc.experiments.paper.fair.study import TRIAL_BYTES, FairSettings

from ._util import SLOW, run


def test_a_fair_budget_beyond_memory_is_refused_by_the_settings():
    with pytest.raises(ValueError, match=r"trials = 1000000000 is 2 x 1000000000 trials a study.*"
                                         r"TiB.*ask for at most \d+ trials"):  # fmt: skip
        FairSettings(trials=10**9)
    assert FairSettings(trials=10_000).trials == 10_000  # 2e4 trials: about 200 MB


def test_the_fair_budget_limit_is_the_memory_limit(monkeypatch):
    monkeypatch.setattr(fair_study, "memory_limit", lambda: (2 * 400 * TRIAL_BYTES, "a test"))
    assert FairSettings(trials=400).trials == 400  # just fits
    with pytest.raises(ValueError, match=r"\(a test\); ask for at most 400 trials"):
        FairSettings(trials=401)


def test_tune_fair_refuses_it_at_once_and_writes_nothing(tmp_path):
    out = tmp_path / "fair"
    t0 = time.monotonic()
    r = run("tune", "--fair", "--trials", str(10**9), "--out", str(out))
    assert r.returncode == 2 and r.stderr.startswith("fosmc: error: trials = 1000000000 ")
    assert r.stderr.count("\n") == 1 and not out.exists()
    assert time.monotonic() - t0 < 60 * SLOW  # no plan of 2e9 trials was built
