"""Processes: Ctrl-C stops at once and cleanly, workers die with their parent, pipes close."""

import os
import signal
import subprocess
import time

import pytest

from fosmc.experiments.sweep.tables import read_rows
from fosmc.experiments.sweep.toml_file import load_sweep

from ._util import (
    SLOW,
    SMALL_SWEEP,
    SMALL_TUNE,
    alive,
    command,
    descendants,
    finish,
    kill_parent,
    load_factor,
    n_runs,
    run,
    start,
    wait_for,
    write,
)

INTERRUPTED = "interrupted; run the same command to resume\n"


def _interrupt(proc: subprocess.Popen) -> tuple[float, str]:
    """SIGINT to the process group; the seconds until the command exits, and its stderr.

    The seconds are divided by :func:`load_factor`, measured just before, so that
    "at once" means the same on a loaded machine as on an idle one.
    """
    slow = load_factor()
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = finish(proc, 60)  # killed and reaped if it does not stop
    return (time.monotonic() - t0) / slow, err


def _trials(db) -> dict[str, int]:
    """The study's trials by state, read directly (no schema set-up that could race the tune)."""
    import sqlite3

    if not db.exists():
        return {}
    try:  # read-write: a reader may have to roll back the journal of a killed writer
        con = sqlite3.connect(db, timeout=10)
        try:
            return dict(con.execute("SELECT state, COUNT(*) FROM trials GROUP BY state"))
        finally:
            con.close()
    except sqlite3.Error:  # not created yet
        return {}


@pytest.mark.parametrize("workers", ["2", "1"])
def test_ctrl_c_stops_a_sweep_at_once_and_it_resumes(tmp_path, workers):
    """Fault: SIGINT to the group of a running sweep (the pool, and in-process)."""
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=1000, horizon=0.5))  # minutes if not stopped
    out = tmp_path / "out"
    proc = start("sweep", str(cfg), "--out", str(out), "--workers", workers, "--quiet")
    assert wait_for(lambda: n_runs(out) >= 2, 120)
    kids = descendants(proc.pid)
    took, err = _interrupt(proc)
    assert proc.returncode == 130 and err == INTERRUPTED, err
    assert took < 2.0, took
    assert wait_for(lambda: not any(alive(k) for k in kids), 5)
    done = n_runs(out)
    assert 2 <= done < 2000
    # the same command resumes; a small sweep of the same folder would be refused, so the
    # resumed runs are checked against the plan directly
    sw = load_sweep(cfg)
    rows = read_rows(out, sw)
    assert len(rows) == done and [r["index"] for r in rows] == sorted(r["index"] for r in rows)


def test_ctrl_c_stops_tune_at_once_and_the_study_resumes_to_the_asked_total(tmp_path):
    """Fault: SIGINT to the group of `fosmc tune --workers 2`."""
    cfg = write(tmp_path, SMALL_TUNE.format(horizon=0.5, trials=2000))
    out = tmp_path / "out"
    proc = start("tune", str(cfg), "--out", str(out), "--batch", "2", "--workers", "2", "--quiet")
    db = out / "tune.db"
    if not wait_for(lambda: db.exists() and _trials(db).get("COMPLETE", 0) >= 2, 120, 0.3):
        _interrupt(proc)  # pragma: no cover - a failure: clean up
        raise AssertionError("tune did not start")
    kids = descendants(proc.pid)
    took, err = _interrupt(proc)
    assert proc.returncode == 130 and err == INTERRUPTED, err
    assert took < 2.0, took
    assert wait_for(lambda: not any(alive(k) for k in kids), 5)
    states = _trials(db)
    assert "RUNNING" not in states  # a trial cut short is marked failed
    total = states["COMPLETE"] + 2
    r = run("tune", str(cfg), "--out", str(out), "--workers", "2", "--quiet",
            "--trials", str(total))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert _trials(db)["COMPLETE"] == total


def _kill_parent_and_check(proc: subprocess.Popen, ready, n_kids: int) -> None:
    if not wait_for(lambda: ready() and len(descendants(proc.pid)) >= n_kids, 120, 0.3):
        os.killpg(proc.pid, signal.SIGKILL)  # pragma: no cover - a failure: clean up
        _, err = finish(proc, 30)
        raise AssertionError(f"the command did not start its workers: {err}")
    survivors = kill_parent(proc, 10.0)
    assert not survivors, f"{survivors} still alive 10 s after the parent died"


def test_sigkill_of_a_sweep_leaves_no_worker(tmp_path):
    """Fault: SIGKILL of the parent of a pool of 2 workers; none survives 10 s."""
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=1000, horizon=0.5))
    out = tmp_path / "out"
    proc = start("sweep", str(cfg), "--out", str(out), "--workers", "2", "--quiet")
    _kill_parent_and_check(proc, lambda: n_runs(out) >= 1, 2)


def test_sigkill_of_tune_leaves_no_worker_and_the_resumed_study_never_overshoots(tmp_path):
    """Fault: SIGKILL of `fosmc tune --batch 2 --workers 2`; no survivor; the resumed study
    gives the asked total."""
    cfg = write(tmp_path, SMALL_TUNE.format(horizon=0.5, trials=2000))
    out = tmp_path / "out"
    db = out / "tune.db"
    proc = start("tune", str(cfg), "--out", str(out), "--batch", "2", "--workers", "2", "--quiet")
    _kill_parent_and_check(proc, lambda: db.exists() and _trials(db).get("COMPLETE", 0) >= 2, 2)
    asked = _trials(db)["COMPLETE"] + 3
    r = run("tune", str(cfg), "--out", str(out), "--batch", "2", "--workers", "2", "--quiet",
            "--trials", str(asked))  # fmt: skip
    assert r.returncode == 0, r.stderr
    time.sleep(1.0)  # an orphan would go on adding trials
    states = _trials(db)
    assert states["COMPLETE"] == asked and "RUNNING" not in states, states


def test_a_closed_stdout_ends_quietly():
    """`fosmc simulate | head -1`: the reader goes away; no message, no traceback."""
    proc = subprocess.Popen(command("simulate", "--horizon", "0.01"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    proc.stdout.close()  # the reader is gone before the first line
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120 * SLOW) == 0
    assert err == "", err
    line = " ".join(command("simulate", "--horizon", "0.01")) + " | head -1"
    r = subprocess.run(["bash", "-c", line], capture_output=True, text=True,
                       timeout=120 * SLOW, check=False)  # fmt: skip
    assert r.stdout.count("\n") == 1 and r.stderr == "", r.stderr


_BIG_RESULTS = """
import time
from fosmc.experiments.runs import executors

def big(i):  # a result of many pipe-fulls: the second worker is killed while it sends it
    time.sleep(0.05 * (i % 2))
    return b"x" * (300 * 2**20)

def interrupt(result):
    raise KeyboardInterrupt

try:
    executors._map_pool(big, [(i,) for i in range(6)], interrupt, 2)
except KeyboardInterrupt:
    print("interrupted", flush=True)
"""


def test_a_worker_killed_while_it_sends_a_result_does_not_hold_the_exit(tmp_path):
    """The pool's manager thread, left reading half a message, once held the exit for ever.

    Without the fix in ``executors._forget_manager`` this process hung 3 of 3 times.
    """
    import sys

    script = write(tmp_path, _BIG_RESULTS, "big.py")
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    out, err = finish(proc, 60)  # killed, reaped and TimeoutExpired raised if it hangs
    assert proc.returncode == 0, err
    assert out == "interrupted\n" and err == ""
