"""The realism study: resumable (a killed study repeats nothing), refused folders, the CLI."""

import argparse
import json
import os

import numpy as np
import pytest

from fosmc.experiments.realism import cli, runner
from fosmc.experiments.realism import conditions as cd
from fosmc.experiments.realism.study import RealismSettings, run_study
from fosmc.experiments.runs.runfiles import ConfigChangedError
from fosmc.sim.platform import compile_platform

ENTRIES = ("case2/AFoFxNTSM/paper", "case2/ATDENTSM/paper")
SMALL = RealismSettings.quick(conditions=("ideal", "model_20"), entries=ENTRIES, horizon=1.5)
N_RUNS = 2 + 2 * 2  # ideal: 2 controllers; model_20: 2 seeds × 2 controllers


@pytest.fixture
def counted(monkeypatch):
    """Count the simulations made (the serial scheduler runs them in this process)."""
    calls = []
    real = runner.simulate_many

    def simulate_many(runs, **k):
        calls.extend([1] * len(runs))
        return real(runs, **k)

    monkeypatch.setattr(runner, "simulate_many", simulate_many)
    return calls


def test_a_killed_study_repeats_nothing(tmp_path, counted):
    out = tmp_path / "study"

    def kill(done, total):
        if done >= 3:  # after the first task: one controller's 3 runs
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(out, SMALL, scheduler="serial", progress=kill)
    first = sorted((out / "runs").glob("run-*.json"))
    assert len(counted) == len(first) == 3 and not (out / "realism.json").exists()
    stamps = {p.name: p.stat().st_mtime_ns for p in first}
    r = run_study(out, SMALL, scheduler="serial")
    here = [compile_platform()["fingerprint"]]
    assert r["counts"] == {"total": N_RUNS, "done_before": 3, "executed": N_RUNS - 3,
                           "skipped": [], "platforms": here}  # fmt: skip
    assert len(counted) == N_RUNS  # every run simulated exactly once
    assert all((out / "runs" / n).stat().st_mtime_ns == s for n, s in stamps.items())
    data = json.loads((out / "realism.json").read_text())
    assert data["counts"]["executed"] == N_RUNS - 3 and data["quick"] is True
    again = run_study(out, SMALL, scheduler="serial")
    assert again["counts"]["executed"] == 0 and len(counted) == N_RUNS
    manifest = json.loads((out / "MANIFEST.json").read_text())
    assert manifest["quick"] is True and "realism.md" in manifest["files"]
    assert manifest["platform"] == compile_platform()
    here = compile_platform()["fingerprint"]  # each run records the platform that computed it
    assert manifest["run_platforms"] == [here]
    for p in (out / "runs").glob("run-*.json"):
        assert json.loads(p.read_text())["row"]["platform"] == here


def test_another_configuration_is_refused_then_restarted(tmp_path, counted):
    out = tmp_path / "study"
    small = RealismSettings.quick(conditions=("ideal",), entries=ENTRIES[:1], horizon=1.5)
    run_study(out, small, scheduler="serial")
    other = RealismSettings.quick(conditions=("ideal",), entries=ENTRIES[:1], horizon=1.2)
    with pytest.raises(ConfigChangedError, match="horizon"):
        run_study(out, other, scheduler="serial")
    r = run_study(out, other, scheduler="serial", restart=True)
    assert r["counts"]["executed"] == 1 and len(counted) == 2


def test_a_foreign_folder_is_refused(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    with pytest.raises(OSError, match=r"realism-study\.json of fosmc realism"):
        run_study(tmp_path, SMALL, scheduler="serial")
    assert (tmp_path / "mine.txt").read_text() == "keep me"


def test_settings_are_checked():
    for bad in ({"horizon": -1.0}, {"seeds": 0}, {"t_w": 30.0}, {"conditions": ("nope",)}):
        with pytest.raises(ValueError):
            RealismSettings(**bad)
    with pytest.raises(ValueError, match="unknown controller entries"):
        RealismSettings(entries=("nope",)).selected_entries()


def test_the_plan_shares_the_draws_between_controllers():
    specs = runner.plan(list(cd.CONDITIONS), [argparse.Namespace(key=k) for k in ENTRIES], 3, 0)
    seeds = {}
    for s in specs:
        seeds.setdefault((s.condition, s.replicate), set()).add(s.seed)
    assert all(len(v) == 1 for v in seeds.values())  # common random numbers
    assert len({s.seed for s in specs if s.condition == "noise"}) == 3
    assert [s.index for s in specs] == list(range(len(specs)))


def parse(*argv):
    p = argparse.ArgumentParser(prog="fosmc")
    cli.add_parser(p.add_subparsers(dest="command"))
    return p.parse_args(["realism", *argv])


def test_cli_options_are_checked(tmp_path):
    with pytest.raises(ValueError, match="--workers"):
        cli.main(parse("--workers", "0", "--out", str(tmp_path / "a")))
    with pytest.raises(ValueError, match="--scheduler"):
        cli.main(parse("--scheduler", "nonsense", "--out", str(tmp_path / "a")))
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(OSError):
        cli.main(parse("--out", str(f)))


@pytest.mark.slow
def test_quick_study_end_to_end(tmp_path, capsys):
    """``fosmc realism --quick``: a finite entry or a recorded divergence for every cell."""
    out = tmp_path / "quick"
    assert cli.main(parse("--quick", "--out", str(out), "--quiet")) == 0
    data = json.loads((out / "realism.json").read_text())
    assert data["quick"] is True
    assert "QUICK" in (out / "realism.md").read_text().splitlines()[0]
    keys = [c["key"] for c in data["conditions"]]
    assert keys == [c.key for c in cd.CONDITIONS]
    entries = [e["key"] for e in data["entries"]]
    assert {"case2/AFoFxNTSM/paper", "case2/ATDENTSM/paper", "case1/FoFxNTSM/paper"} <= set(entries)
    for c in keys:
        for e in entries:
            cell = data["cells"][c][e]
            assert cell["status"] != "missing", (c, e)
            assert cell["n"] >= 1
            if cell["status"] == "diverged":
                assert cell["n_diverged"] == cell["n"] and cell["first_divergence"]
            else:
                assert np.isfinite(cell["metrics"]["rms_steady"]["median"])
    for v in data["verdicts"]:
        assert set(v["per_condition"]) == set(keys)
    for name in ("realism.html", "realism_heatmap.png", "realism_torque_saturation.png",
                 "realism_encoder_error.png", "MANIFEST.json"):  # fmt: skip
        assert (out / name).is_file(), name
    assert "quick realism study" in capsys.readouterr().out


def test_the_report_says_when_runs_come_from_several_platforms():
    from fosmc.experiments.realism.report import _platforms

    assert _platforms(["a1"]) == " Every run was computed on one platform (a1)."
    two = _platforms(["a1", "b2"])
    assert "2 platforms (a1, b2)" in two and "rerun on one platform" in two
    assert _platforms([]) == ""


def test_the_tables_do_not_depend_on_the_executor_the_workers_or_the_batch_size(tmp_path):
    small = RealismSettings.quick(conditions=("ideal", "torque_50"), entries=ENTRIES, horizon=1.5)
    pool = run_study(tmp_path / "pool", small, workers=2)
    dask = run_study(tmp_path / "dask", small, scheduler="local", workers=2)
    one = run_study(tmp_path / "one", small, scheduler="serial", batch_size=1)  # a run a task
    big = run_study(tmp_path / "big", small, workers=2, batch_size=16)  # a controller a task
    assert dask["cells"] == pool["cells"] == one["cells"] == big["cells"]
    a = json.loads((tmp_path / "pool" / "realism.json").read_text())
    a.pop("date", None)
    for other in ("dask", "one", "big"):
        b = json.loads((tmp_path / other / "realism.json").read_text())
        b.pop("date", None)
        assert a == b, other


def test_a_study_killed_while_replacing_its_folder_resumes_from_it(tmp_path, counted):
    out = tmp_path / "study"
    small = RealismSettings.quick(conditions=("ideal",), entries=ENTRIES, horizon=1.5)
    run_study(out, small, scheduler="serial")
    assert len(counted) == 2
    aside = tmp_path / ".study.old-abcd1234"  # where fosmc._io.swap_in's first rename puts it
    aside.mkdir()
    os.rename(out, aside / "previous")  # killed before the second rename
    with pytest.warns(UserWarning, match="put back"):
        again = run_study(out, small, scheduler="serial")
    assert again["counts"]["executed"] == 0 and len(counted) == 2  # its runs were found
    assert (out / "realism.md").is_file() and not aside.exists()
