"""SIGTERM (``kill PID``, a batch scheduler's stop) is the same clean stop as Ctrl-C.

Sent to the command alone, not to its process group: the command stops its
workers itself, says one line, leaves no half-written output and ends with
128 + 15.
"""

import signal
import time

import pytest

from fosmc.experiments.sweep.tables import read_rows
from fosmc.experiments.sweep.toml_file import load_sweep

from ._util import (
    SLOW,
    SMALL_SWEEP,
    alive,
    descendants,
    finish,
    load_factor,
    n_runs,
    start,
    wait_for,
)
from ._util import write as write_file

TERM = 128 + signal.SIGTERM


def _terminate(proc) -> tuple[float, str]:
    """SIGTERM to the command only; the seconds (over the load factor) until it ends, stderr."""
    slow = load_factor()
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = finish(proc, 60)
    return (time.monotonic() - t0) / slow, err


def test_sigterm_of_a_sweep_stops_its_pool_and_it_resumes(tmp_path):
    cfg = write_file(tmp_path, SMALL_SWEEP.format(runs=1000, horizon=0.5))
    out = tmp_path / "out"
    proc = start("sweep", str(cfg), "--out", str(out), "--workers", "2", "--quiet")
    assert wait_for(lambda: n_runs(out) >= 2 and len(descendants(proc.pid)) >= 2, 120)
    kids = descendants(proc.pid)
    took, err = _terminate(proc)
    assert proc.returncode == TERM, err
    assert err == "interrupted; run the same command to resume\n", err  # one line, no traceback
    assert took < 3.0, took
    assert wait_for(lambda: not any(alive(k) for k in kids), 5)
    rows = read_rows(out, load_sweep(cfg))
    assert len(rows) == n_runs(out) >= 2  # what was done is kept, whole


@pytest.mark.slow  # 15-30 s: the full reproduction starts its pool; in .ci/run's hog step
def test_sigterm_of_reproduce_leaves_nothing_and_no_worker(tmp_path):
    out = tmp_path / "r"
    proc = start("reproduce", "--quiet", "--out", str(out))
    # into its simulations: the pool's workers are up (a pool of every core, at least 2)
    assert wait_for(lambda: len(descendants(proc.pid)) >= 2, 120)
    time.sleep(3.0)
    assert proc.poll() is None, "finished before the signal"
    kids = descendants(proc.pid)
    took, err = _terminate(proc)
    assert proc.returncode == TERM, err
    assert err.splitlines() == [
        "interrupted; the output folder was left as it was (nothing half-written)"
    ], err
    assert took < 3.0, took
    assert wait_for(lambda: not any(alive(k) for k in kids), 5)
    assert [p.name for p in tmp_path.iterdir()] == ["r"] and not any(out.iterdir())


@pytest.mark.slow  # 15 s each; in .ci/run's hog step
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_the_fair_search_in_this_process_stops_in_one_line(tmp_path, sig):
    """`tune --fair --workers 1` runs Optuna here: no traceback of the trial it cut short."""
    out = tmp_path / "fair"
    proc = start("tune", "--fair", "--trials", "50", "--case", "2", "--workers", "1",
                 "--quiet", "--out", str(out))  # fmt: skip
    time.sleep(12.0 * SLOW)  # past the compiles, into the trials (about 0.2 s each)
    assert proc.poll() is None, "finished before the signal"
    proc.send_signal(sig)
    _, err = finish(proc, 60)
    assert proc.returncode == 128 + sig, err
    assert err == "interrupted; the finished studies are kept: run the same command to resume\n"
