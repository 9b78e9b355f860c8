"""The whole suite: Ctrl-C reaches the commands the tests start, however pytest was started.

A shell starts a background job (``pytest &``, ``nohup ... &``) with SIGINT
ignored, and an ignored signal stays ignored across ``exec``: every ``fosmc``
command a test starts would then ignore the SIGINT that the Ctrl-C tests send
(the sweep ran to its end with status 0). A handled signal is reset to its
default by ``exec``, so handling SIGINT here gives each child Python's own
KeyboardInterrupt again, as from a terminal.
"""

import json
import os
import signal
import time
from pathlib import Path

import pytest

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


# Where the suite's time goes (issue 23): with FOSMC_TEST_TIMES set to a folder, each test's
# wall time and the part of it that numba spent compiling in the test's own process (the
# top-level "numba:compile" events; a compile inside a child process counts as run time) go
# to <folder>/times-<pid>.jsonl, one line a test; tools/test_times.py sums them.
_TIMES = os.environ.get("FOSMC_TEST_TIMES")


class _CompileClock:
    """Seconds spent in outermost numba compiles (a compile nests its callees' compiles)."""

    def __init__(self) -> None:
        self.depth, self.start, self.total = 0, 0.0, 0.0

    def on_start(self, event) -> None:
        if self.depth == 0:
            self.start = time.perf_counter()
        self.depth += 1

    def on_end(self, event) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.total += time.perf_counter() - self.start


def _times_file() -> Path:
    folder = Path(_TIMES)
    if folder.is_symlink() or not folder.is_dir() or folder.stat().st_uid != os.getuid():
        raise pytest.UsageError(f"FOSMC_TEST_TIMES={_TIMES!r} is not a folder of yours")
    return folder / f"times-{os.getpid()}.jsonl"


if _TIMES:
    from numba.core import event as _numba_event

    _CLOCK = _CompileClock()
    _listener = type("_Listener", (_numba_event.Listener,), {
        "on_start": lambda self, ev: _CLOCK.on_start(ev),
        "on_end": lambda self, ev: _CLOCK.on_end(ev),
    })()  # fmt: skip
    _numba_event.register("numba:compile", _listener)

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        before, t0 = _CLOCK.total, time.perf_counter()
        yield
        row = {"test": item.nodeid, "seconds": time.perf_counter() - t0,
               "compile": _CLOCK.total - before}  # fmt: skip
        fd = os.open(_times_file(), os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o600)
        with os.fdopen(fd, "a") as f:
            f.write(json.dumps(row) + "\n")
