"""fosmc sweep and tune: never through a symlink, never into another command's folder, and
--restart deletes only what they wrote."""

import json
from pathlib import Path

import pytest

from fosmc.cli import main
from fosmc.experiments.runs import Executor
from fosmc.experiments.runs.runfiles import clear_folder
from fosmc.experiments.sweep.study import run_sweep
from fosmc.experiments.sweep.toml_file import load_sweep

SWEEP = """
[sweep]
runs = 1
seed = 3

[controller]
name = "SMC"

[scenario]
case = 2
horizon = 0.05

[axes]
k = [15.0, 25.0]
"""
TUNE = """
[controller]
name = "SMC"

[scenario]
case = 1
horizon = 0.05

[axes]
k = { low = 5.0, high = 50.0, log = true }

[tune]
trials = 2
seed = 1
"""
RUN = {"format": 3, "spec": "0" * 64, "row": {"index": 0}, "sha256": "0" * 64}


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (its relative path -> its bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip


def realism_like(out: Path) -> None:
    """The record and a run file of a realism study (as its folder holds them)."""
    (out / "runs").mkdir(parents=True)
    (out / "runs" / "run-000000.json").write_text(json.dumps(RUN))
    record = {"kind": "realism-study", "fingerprint": "f" * 64, "fosmc": "0", "config": {}}
    (out / "realism-study.json").write_text(json.dumps(record))


def reproduce_like(out: Path) -> None:
    out.mkdir(parents=True)
    (out / "report.md").write_text("a reproduction")
    (out / "MANIFEST.json").write_text(json.dumps(
        {"producer": "fosmc", "command": "reproduce", "files": ["report.md"]}))  # fmt: skip


@pytest.fixture
def sw(tmp_path):
    (tmp_path / "sweep.toml").write_text(SWEEP)
    return load_sweep(tmp_path / "sweep.toml")


@pytest.mark.parametrize("restart", [False, True])
@pytest.mark.parametrize("other", [realism_like, reproduce_like])
def test_a_sweep_stays_out_of_another_commands_folder(tmp_path, sw, other, restart):
    out = tmp_path / "other"
    other(out)
    before = tree(out)
    with pytest.raises(OSError, match=r"holds (a study|the output) of fosmc (realism|reproduce)"):
        run_sweep(sw, out, executor=Executor("serial"), restart=restart)
    assert tree(out) == before


def test_restart_keeps_a_record_and_files_that_are_not_fosmcs(tmp_path, sw):
    out = tmp_path / "mine"
    (out / "runs").mkdir(parents=True)
    (out / "sweep.json").write_text('{"my": "sweep settings"}')
    (out / "results.csv").write_text("a,b\n1,2\n")
    before = tree(out)
    with pytest.raises(OSError, match=r"sweep\.json is not a record of fosmc sweep"):
        run_sweep(sw, out, executor=Executor("serial"), restart=True)
    assert tree(out) == before
    (out / "sweep.json").unlink()  # a table without the record: not the sweep's to overwrite
    with pytest.raises(OSError, match=r"holds results\.csv but no sweep\.json"):
        run_sweep(sw, out, executor=Executor("serial"), restart=True)
    assert tree(out) == {k: v for k, v in before.items() if k != "sweep.json"}
    (out / "results.csv").unlink()
    run_sweep(sw, out, executor=Executor("serial"), restart=True)  # nothing of others': it runs
    (out / "runs" / "run-000009.json").write_text("not a run file, of the run files' name")
    clear_folder(out, "sweep")  # the sweep's own files go, the stray one stays
    assert sorted(p.name for p in out.rglob("*") if not p.name.startswith(".")) == [
        "run-000009.json", "runs"]  # fmt: skip


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_a_symlink_as_out_is_refused_and_its_target_untouched(tmp_path, capsys, command):
    cfg = tmp_path / "c.toml"
    cfg.write_text(SWEEP if command == "sweep" else TUNE)
    target = tmp_path / "target"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    link = tmp_path / "link"
    link.symlink_to(target)
    assert main([command, str(cfg), "--out", str(link), "--quiet"]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert sorted(p.name for p in target.iterdir()) == ["notes.txt"]  # not even a lock file
