"""Helpers of the hardening tests: the command in a subprocess, and processes seen in /proc.

Time limits on a loaded machine. The suite must pass while other jobs share
the cores (CI runs it beside two CPU hogs, ``.ci/run``). Every limit here is a
limit measured on the development machine times :func:`load_factor`, how much
slower a fixed piece of Python runs now than it ran there (>= 1): the waits of
:func:`wait_for`, :func:`run` and :func:`kill_parent` by the factor measured at
import (:data:`SLOW`), a claim such as "stops at once" by the factor measured
just before (``load_factor()``). Every process :func:`start` makes is reaped
after its test (``conftest.py``): killed if it still runs, its pipes closed,
so that a test that failed by a timeout leaves no ResourceWarning to the next.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

SMALL_SWEEP = """
[sweep]
runs = {runs}
seed = 3

[controller]
name = "SMC"

[robot]
perturbation = 0.1

[scenario]
case = 2
horizon = {horizon}
disturbance_scale = [0.5, 1.5]
initial_error = 0.02

[axes]
k = [15.0, 25.0]
"""

SMALL_TUNE = """
[controller]
name = "SMC"

[scenario]
case = 1
horizon = {horizon}

[axes]
k = {{ low = 5.0, high = 50.0, log = true }}
lam = {{ low = 2.0, high = 20.0 }}

[tune]
trials = {trials}
seed = 1
"""


# Seconds of _work(), best of 3, on the development machine (2 cores, other jobs beside;
# 0.036 s there with two CPU hogs running, a factor of 2.1).
REFERENCE_WORK = 0.017


def _work() -> float:
    t0 = time.perf_counter()
    s = 0
    for i in range(200_000):
        s += i * i
    return time.perf_counter() - t0


def load_factor() -> float:
    """How much slower this machine runs Python now than the development machine did.

    Returns
    -------
    float
        The best of three timings of a fixed loop over its time there, in [1, 20].
    """
    return min(max(min(_work() for _ in range(3)) / REFERENCE_WORK, 1.0), 20.0)


SLOW = load_factor()  # at import: the scale of the waits below
_STARTED: list[subprocess.Popen] = []


def write(folder: Path, text: str, name: str = "config.toml") -> Path:
    """Write ``text`` to ``folder/name``; return the path."""
    p = folder / name
    p.write_text(text)
    return p


def command(*args: str) -> list[str]:
    """The ``fosmc`` command line, run by this interpreter."""
    return [sys.executable, "-m", "fosmc.cli", *args]


def start(*args: str, **kw) -> subprocess.Popen:
    """Start ``fosmc`` in a new session (its own process group), pipes for its output.

    The process is reaped after the test (:func:`reap`), whatever happens.
    """
    proc = subprocess.Popen(command(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kw)  # fmt: skip
    _STARTED.append(proc)
    return proc


def finish(proc: subprocess.Popen, timeout: float = 60) -> tuple[str, str]:
    """``proc.communicate`` within ``timeout`` x :data:`SLOW` s; on a timeout, killed and reaped.

    Returns
    -------
    out, err : str
        What it wrote. On a timeout its group is killed, its pipes read to their
        end and closed, and ``subprocess.TimeoutExpired`` raised.
    """
    try:
        return proc.communicate(timeout=timeout * SLOW)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        proc.communicate()
        raise


def _kill_group(proc: subprocess.Popen) -> None:
    import signal

    with contextlib.suppress(OSError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        proc.kill()


def reap() -> None:
    """Kill every process :func:`start` made that still runs, and close its pipes."""
    while _STARTED:
        proc = _STARTED.pop()
        if proc.poll() is None:
            _kill_group(proc)
        with contextlib.suppress(Exception):
            proc.communicate(timeout=30)
        for pipe in (proc.stdin, proc.stdout, proc.stderr):
            if pipe is not None:
                with contextlib.suppress(OSError):
                    pipe.close()
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=30)


def run(*args: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    """Run ``fosmc`` to its end (within ``timeout`` x :data:`SLOW` s)."""
    return subprocess.run(command(*args), capture_output=True, text=True,
                          timeout=timeout * SLOW, check=False, **kw)  # fmt: skip


def wait_for(cond: Callable[[], bool], timeout: float, step: float = 0.05) -> bool:
    """Poll ``cond`` until it holds or ``timeout`` x :data:`SLOW` s pass; whether it held."""
    end = time.monotonic() + timeout * SLOW
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()


def _stat(pid: int) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read().decode("ascii", "replace")
    except OSError:
        return None
    return text.rsplit(")", 1)[-1].split()


def alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie is dead)."""
    f = _stat(pid)
    return f is not None and f[0] not in ("Z", "X")


def descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid``, from /proc."""
    parents: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            f = _stat(int(d))
            if f is not None and f[0] not in ("Z", "X"):
                parents[int(d)] = int(f[1])
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = {c for c, pp in parents.items() if pp == p}
        todo += list(kids - out)
        out |= kids
    return out


def n_runs(out: Path) -> int:
    """Committed run files in a sweep folder."""
    d = out / "runs"
    return len(list(d.glob("run-*.json"))) if d.is_dir() else 0


def needs_ur5() -> None:
    """Skip unless the UR5 example (pinocchio and example-robot-data) can be loaded."""
    import pytest

    pytest.importorskip("pinocchio")
    from fosmc.robots.urdf import example_urdf

    try:
        example_urdf("ur5")
    except FileNotFoundError:
        pytest.skip("example-robot-data is not installed")


def kill_parent(proc: subprocess.Popen, grace: float = 10.0) -> list[int]:
    """SIGKILL ``proc`` alone; return its descendants still alive ``grace`` s later (then killed).

    The pipes are read only after the check, since a surviving worker would hold them open.
    """
    import signal

    kids = descendants(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30 * SLOW)
    wait_for(lambda: not any(alive(k) for k in kids), grace)
    survivors = [k for k in kids if alive(k)]
    for k in survivors:  # clean up after a failure
        with contextlib.suppress(OSError):
            os.kill(k, signal.SIGKILL)
    finish(proc, 30)
    return survivors
