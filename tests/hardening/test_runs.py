"""Sweep and tune folders: nothing lost, nothing mixed, nothing written through a symlink."""

import errno
import json
import os
import shutil
import signal

import pytest

from fosmc import _io
from fosmc._io import atomic_write_text
from fosmc.cli import main
from fosmc.experiments import runs, sweep
from fosmc.experiments.runs import Executor
from fosmc.experiments.sweep import study as sweep_study
from fosmc.experiments.sweep.study import run_sweep
from fosmc.experiments.sweep.tables import read_rows
from fosmc.experiments.sweep.toml_file import load_sweep

from ._util import SMALL_SWEEP, SMALL_TUNE, kill_parent, n_runs, start, wait_for, write


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "message"} for r in rows]


@pytest.fixture
def small(tmp_path):
    """A 4-run sweep (2 grid points x 2 runs) of 0.05 s."""
    return load_sweep(write(tmp_path, SMALL_SWEEP.format(runs=2, horizon=0.05)))


def _cli(cfg, out, *extra):
    return main(["sweep", str(cfg), "--out", str(out), "--workers", "1", "--quiet", *extra])


# --- resume checks the configuration --------------------------------------------------------
def test_a_changed_config_is_refused_and_restart_starts_over(tmp_path, capsys):
    a = write(tmp_path, SMALL_SWEEP.format(runs=2, horizon=0.05), "a.toml")
    b = write(tmp_path, SMALL_SWEEP.format(runs=2, horizon=0.1), "b.toml")
    out = tmp_path / "out"
    assert _cli(a, out) == 0
    capsys.readouterr()
    assert _cli(b, out) == 2  # today: the old runs are kept, silently
    err = capsys.readouterr().err
    assert "holds the runs of a different configuration (scenario.horizon: 0.05 -> 0.1)" in err
    assert "--restart" in err and "Traceback" not in err
    assert [r["index"] for r in read_rows(out)] == [0, 1, 2, 3]  # untouched
    assert _cli(b, out, "--restart") == 0
    rows = read_rows(out)
    assert len(rows) == 4
    fresh = tmp_path / "fresh"
    assert _cli(b, fresh) == 0
    assert _strip(rows) == _strip(read_rows(fresh))  # restarted = run afresh, bit for bit


def test_the_same_config_spelled_differently_resumes(tmp_path, capsys):
    text = SMALL_SWEEP.format(runs=2, horizon=0.05)
    a = write(tmp_path, text, "a.toml")
    b = write(tmp_path, text.replace("k = [15.0, 25.0]", "k = [15, 25]") + "\n# a comment\n",
              "b.toml")  # fmt: skip
    out = tmp_path / "out"
    assert _cli(a, out) == 0 and _cli(b, out) == 0
    assert "resuming: 4 of 4 runs already done" in capsys.readouterr().err


def test_runs_without_a_fingerprint_are_refused(tmp_path, small):
    out = tmp_path / "out"
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    (out / "sweep.json").unlink()
    with pytest.raises(runs.ConfigChangedError, match=r"holds runs but no sweep\.json"):
        run_sweep(small, out, executor=Executor(scheduler="serial"))


def test_a_changed_tune_config_is_refused(tmp_path, capsys):
    a = write(tmp_path, SMALL_TUNE.format(horizon=0.01, trials=1), "a.toml")
    b = write(tmp_path, SMALL_TUNE.format(horizon=0.02, trials=1), "b.toml")
    out = str(tmp_path / "out")
    assert main(["tune", str(a), "--out", out, "--quiet"]) == 0
    assert main(["tune", str(b), "--out", out, "--quiet"]) == 2
    assert "holds the trials of a different configuration" in capsys.readouterr().err
    assert main(["tune", str(b), "--out", out, "--quiet", "--restart"]) == 0
    assert "1 trials in" in capsys.readouterr().out


# --- a lock ---------------------------------------------------------------------------------
def test_a_second_sweep_into_a_busy_folder_is_refused(tmp_path, small):
    out = tmp_path / "out"
    out.mkdir()
    with _io.folder_lock(out, "fosmc sweep"):
        with pytest.raises(_io.FolderBusyError, match="in use by another fosmc sweep"):
            run_sweep(small, out, executor=Executor(scheduler="serial"))
    run_sweep(small, out, executor=Executor(scheduler="serial"))  # free again
    assert n_runs(out) == 4


def test_two_sweeps_at_once_do_not_mix(tmp_path):
    """Fault: a second `fosmc sweep` into the folder of a running one refuses; no row is mixed."""
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=2000, horizon=0.5))  # far longer than the test
    other = write(tmp_path, SMALL_SWEEP.format(runs=2000, horizon=0.3), "other.toml")
    out = tmp_path / "out"
    first = start("sweep", str(cfg), "--out", str(out), "--workers", "1", "--quiet")
    try:
        assert wait_for(lambda: n_runs(out) >= 2, 120), first.communicate(timeout=5)
        for c in (cfg, other):  # the same sweep, or another: both refused while it runs
            second = start("sweep", str(c), "--out", str(out), "--workers", "1", "--quiet")
            _, err = second.communicate(timeout=60)
            assert second.returncode == 2, err
            assert "is in use by another fosmc sweep (pid" in err and "Traceback" not in err
        os.killpg(first.pid, signal.SIGINT)
        first.communicate(timeout=30)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.communicate(timeout=30)
    sw = load_sweep(cfg)
    rows = read_rows(out, sw)
    assert len(rows) == n_runs(out) and len({r["index"] for r in rows}) == len(rows)
    assert all(r["status"] == "ok" for r in rows)


# --- run files carry their spec's hash --------------------------------------------------------
def test_a_stray_run_file_is_named_and_not_counted(tmp_path, small):
    """Fault: a stray run-000999.json (today an extra row) and a foreign file."""
    out = tmp_path / "out"
    table = run_sweep(small, out, executor=Executor(scheduler="serial"))
    before = read_rows(out)
    shutil.copy(out / "runs" / "run-000001.json", out / "runs" / "run-000999.json")
    (out / "runs" / "notes.txt").write_text("mine")
    with pytest.warns(runs.SweepWarning) as rec:
        run_sweep(small, out, executor=Executor(scheduler="serial"))
    msg = str(rec[0].message)
    assert "2 file(s) not counted" in msg and "run-000999.json: run 999 is not in this sweep" in msg
    assert "notes.txt" in msg
    with pytest.warns(runs.SweepWarning, match="run-000999.json"):
        rows = read_rows(out)
    assert rows == before
    import pyarrow.parquet as pq

    assert sorted(pq.read_table(table).to_pydict()["index"]) == [0, 1, 2, 3]


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "truncated"),
        (lambda p: p.write_text(p.read_text().replace('"status": "ok"', '"status": "okay"')),
         "edited: its checksum does not match"),
        (lambda p: p.write_text(json.dumps(json.loads(p.read_text())["row"])),
         "not a run file of this fosmc version"),
    ],
)  # fmt: skip
def test_a_damaged_run_file_is_named_and_the_run_redone(tmp_path, small, damage, reason):
    out = tmp_path / "out"
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    before = read_rows(out)
    damage(out / "runs" / "run-000002.json")
    with pytest.warns(runs.SweepWarning, match=f"run-000002.json: {reason}"):
        assert len(read_rows(out)) == 3  # never counted
    with pytest.warns(runs.SweepWarning, match="run-000002.json"):
        run_sweep(small, out, executor=Executor(scheduler="serial"))
    assert _strip(read_rows(out)) == _strip(before)  # redone, bit for bit


def test_another_sweeps_run_file_is_detected(tmp_path, small):
    other = sweep.Sweep(**{**small.__dict__, "seed": 4})
    run_sweep(small, tmp_path / "a", executor=Executor(scheduler="serial"))
    run_sweep(other, tmp_path / "b", executor=Executor(scheduler="serial"))
    shutil.copy(tmp_path / "b" / "runs" / "run-000000.json", tmp_path / "a" / "runs")
    with pytest.warns(runs.SweepWarning, match="run-000000.json: not run 0 of this sweep"):
        run_sweep(small, tmp_path / "a", executor=Executor(scheduler="serial"))
    assert _strip(read_rows(tmp_path / "a")) != _strip(read_rows(tmp_path / "b"))


# --- a failed write is not a failed run --------------------------------------------------------
def test_a_failed_trace_write_leaves_the_run_to_be_done_again(tmp_path, small, monkeypatch):
    out = tmp_path / "out"
    real = sweep_study.atomic_save_path

    def flaky(path, save):
        if path.name == "run-000001.npz":
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real(path, save)

    monkeypatch.setattr(sweep_study, "atomic_save_path", flaky)
    why = r"1 of 4 runs could not be saved \(first: run 1: .*Permission denied"
    with pytest.raises(sweep.SweepIncomplete, match=why):
        run_sweep(small, out, save_traces=True, executor=Executor(scheduler="serial"))
    assert not (out / "runs" / "run-000001.json").exists()  # not recorded as failed
    assert [r["index"] for r in read_rows(out)] == [0, 2, 3]
    monkeypatch.setattr(sweep_study, "atomic_save_path", real)  # the folder is fixed
    run_sweep(small, out, save_traces=True, executor=Executor(scheduler="serial"))
    rows = read_rows(out)
    assert [r["status"] for r in rows] == ["ok"] * 4
    assert sorted(p.name for p in (out / "traces").iterdir()) == [
        f"run-{i:06d}.npz" for i in range(4)
    ]
    run_sweep(small, tmp_path / "clean", executor=Executor(scheduler="serial"))
    assert _strip(rows) == _strip(read_rows(tmp_path / "clean"))


# --- temporary files never follow a symlink --------------------------------------------------
def test_planted_symlinks_are_never_written_through(tmp_path, small):
    """Fault: symlinks at the old fixed temporary names and at the targets."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / ".results.parquet.tmp").symlink_to(victim)  # the old fixed name of the table
    (out / "results.parquet").symlink_to(victim)
    (out / "runs" / ".run-000000.json.tmp").symlink_to(victim)
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    assert victim.read_text() == "precious"
    assert not (out / "results.parquet").is_symlink() and n_runs(out) == 4
    link = tmp_path / "report.txt"
    link.symlink_to(victim)
    atomic_write_text(link, "new")
    assert victim.read_text() == "precious" and link.read_text() == "new"
    assert not link.is_symlink()


def test_a_symlinked_lock_file_is_refused(tmp_path, small):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    (out / ".fosmc.lock").symlink_to(victim)
    with pytest.raises(OSError, match="is a symbolic link"):
        run_sweep(small, out, executor=Executor(scheduler="serial"))
    assert victim.read_text() == "precious"


def test_concurrent_writes_of_the_table_do_not_collide(tmp_path, small):
    """Today the fixed `.results.parquet.tmp` of two writers collides."""
    import threading

    out = tmp_path / "out"
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    rows = read_rows(out)
    errors = []

    def writer():
        try:
            for _ in range(20):
                sweep.write_table(out, rows)
        except OSError as exc:
            errors.append(exc)

    threads = [threading.Thread(target=writer) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert not [p.name for p in out.iterdir() if p.name.startswith(".results")]
    import pyarrow.parquet as pq

    assert pq.read_table(out / "results.parquet").to_pydict()["index"] == [0, 1, 2, 3]


def test_stale_temporary_files_of_a_killed_run_are_removed(tmp_path, small):
    out = tmp_path / "out"
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    stale = out / "runs" / ".run-000001.json.abc123.tmp"
    stale.write_text("{")
    run_sweep(small, out, executor=Executor(scheduler="serial"))
    assert not stale.exists()


def test_the_lock_is_released_when_its_holder_dies(tmp_path):
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=2000, horizon=0.5))
    out = tmp_path / "out"
    proc = start("sweep", str(cfg), "--out", str(out), "--workers", "2", "--quiet")
    assert wait_for(lambda: n_runs(out) >= 1, 120)
    assert not kill_parent(proc)  # the parent only: its workers follow it

    def free() -> bool:
        try:
            with _io.folder_lock(out, "test"):
                return True
        except _io.FolderBusyError:
            return False

    assert wait_for(free, 10)
