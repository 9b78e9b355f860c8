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


def test_realism_counts_its_runs_as_its_plan_builds_them():
    from fosmc.experiments.realism import runner
    from fosmc.experiments.realism.size import n_runs
    from fosmc.experiments.realism.study import RealismSettings

    st = RealismSettings.quick()
    conds, ents = st.selected_conditions(), st.selected_entries()
    for seeds in (1, 3):
        assert n_runs(conds, len(ents), seeds) == len(runner.plan(conds, ents, seeds, 0))


def test_realism_refuses_seeds_beyond_memory_or_disk(tmp_path, monkeypatch):
    from fosmc.experiments.realism import size
    from fosmc.experiments.realism.study import RealismSettings

    st = RealismSettings.quick()
    conds, ents = st.selected_conditions(), len(st.selected_entries())
    n8 = size.n_runs(conds, ents, 8)
    with pytest.raises(ValueError, match=r"seeds = 1000000000 makes .* runs, .* in memory"):
        size.check_size(conds, ents, 10**9, tmp_path)
    assert size.check_size(conds, ents, 8, tmp_path) == n8
    # the bound is the memory limit ...
    monkeypatch.setattr(size, "memory_limit", lambda: (n8 * size.SPEC_BYTES, "a test"))
    assert size.check_size(conds, ents, 8, tmp_path) == n8
    with pytest.raises(ValueError, match=r"\(a test\); at most 8 seeds fit"):
        size.check_size(conds, ents, 9, tmp_path)
    # ... and the free disk of the output folder, for its run files
    monkeypatch.setattr(size, "memory_limit", lambda: (2**60, "a test"))
    monkeypatch.setattr(size, "_disk_free", lambda out: n8 * size.RUN_FILE_BYTES)
    with pytest.raises(ValueError, match=r"for its run files, more than .* at most 8 seeds fit"):
        size.check_size(conds, ents, 9, tmp_path / "not" / "yet")


def test_fosmc_realism_refuses_it_at_once_and_creates_no_folder(tmp_path):
    out = tmp_path / "rz"
    r = run("realism", "--seeds", str(10**9), "--out", str(out), "--quiet")
    assert r.returncode == 2 and r.stderr.startswith("fosmc: error: seeds = 1000000000 makes ")
    assert r.stderr.count("\n") == 1 and not out.exists()
