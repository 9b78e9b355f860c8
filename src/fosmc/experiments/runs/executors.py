"""One ``map`` over three executors: this process, a process pool, or a Dask cluster.

Worker processes ignore Ctrl-C (the parent stops them at once) and die with
their parent, however it dies; a Dask cluster's workers inherit an ignored
SIGINT, and an interrupted cluster closes quietly. The helpers that do this
(:func:`worker_init`, :func:`sigint_blocked`, :func:`stop_processes`, ...)
are shared with ``fosmc tune``'s workers.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from ..._extras import require

__all__ = [
    "cleanup_shielded",
    "map_tasks",
    "proc_start",
    "quiet_interrupted_trials",
    "sigint_blocked",
    "sigint_ignored",
    "stop_processes",
    "worker_init",
]


# --- processes --------------------------------------------------------------------------------
def proc_start(pid: int) -> str | None:
    """The start time of process ``pid`` (from /proc), or None if it is gone or a zombie.

    Parameters
    ----------
    pid : int
        The process id.

    Returns
    -------
    str or None
        Field 22 of ``/proc/<pid>/stat``, in clock ticks since boot (with the pid, it
        names the process even if the pid is reused); ``"?"`` if it cannot be read.
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read().decode("ascii", "replace")
    except FileNotFoundError:
        return None
    except OSError:
        return "?"
    fields = stat.rsplit(")", 1)[-1].split()
    if not fields or fields[0] in ("Z", "X"):
        return None
    return fields[19] if len(fields) > 19 else "?"


def _alive(pid: int, start: str | None) -> bool:
    if os.path.isdir("/proc"):
        now = proc_start(pid)
        return now is not None and (start is None or now == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def worker_init(parent: int, start: str | None = None) -> None:
    """Set up a worker process: ignore Ctrl-C (the parent stops it), die with the parent.

    The parent's death is noticed twice: by the kernel (``PR_SET_PDEATHSIG``
    on Linux, for a worker forked by the parent), and by a thread that checks
    every half second that the parent (pid and start time) still exists.

    Parameters
    ----------
    parent : int
        The parent's pid.
    start : str, optional
        The parent's start time (:func:`proc_start`); default read now.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked worker has the CLI's handler
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    if start is None:
        start = proc_start(parent)
    if not _alive(parent, start):
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if not _alive(parent, start):
                os._exit(1)

    threading.Thread(target=watch, name="fosmc-parent-watch", daemon=True).start()
    warnings.showwarning = _show_warning


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """One line per warning: ``fosmc: warning: <message>``."""
    with contextlib.suppress(OSError, ValueError):
        print(f"fosmc: warning: {message}", file=file or sys.stderr, flush=True)


@contextlib.contextmanager
def sigint_blocked() -> Iterator[None]:
    """Hold Ctrl-C (and SIGTERM) back while worker processes are forked (they inherit the mask).

    A worker unblocks both once it has set them up (:func:`worker_init`); this
    process gets a held signal when the block ends.
    """
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not \
            threading.main_thread():  # fmt: skip
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore Ctrl-C while child processes are started, so that they inherit ``SIG_IGN``.

    A Ctrl-C in this window (the start of a Dask cluster) is acted on at its end.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit = []
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with sigint_blocked():  # a SIGINT now stays pending until the mask is restored ...
            yield
            signal.signal(signal.SIGINT, lambda *a: hit.append(1))
    finally:
        signal.signal(signal.SIGINT, old)  # ... and is then delivered to this handler
    if hit and callable(old):
        old(signal.SIGINT, None)


@contextlib.contextmanager
def cleanup_shielded() -> Iterator[None]:
    """Ignore further Ctrl-Cs while an interrupted run cleans up (one is enough)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def stop_processes(procs: Iterable) -> None:
    """Terminate worker processes now (SIGTERM, then SIGKILL after 1 s) and reap them.

    Parameters
    ----------
    procs : iterable of multiprocessing.Process or None
        The workers; ``None`` entries are skipped, and errors are ignored.
    """
    procs = [p for p in procs if p is not None]
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(1.0)
            if p.is_alive():
                p.kill()
                p.join(1.0)


class _NoInterruptedTrials(logging.Filter):
    """Drops Optuna's report of a trial that a Ctrl-C cut short (its traceback, its value).

    The command says in one line that it was interrupted; Optuna's warning would
    add the traceback of the KeyboardInterrupt inside the objective.
    """

    def __init__(self) -> None:
        super().__init__()
        self.cut: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        number = re.match(r"Trial (\d+) failed", record.getMessage())
        if number is None:
            return True
        if isinstance(exc, KeyboardInterrupt):
            self.cut.add(number.group(1))
            return False
        return number.group(1) not in self.cut


_TRIAL_FILTER = _NoInterruptedTrials()


def quiet_interrupted_trials() -> None:
    """Have Optuna say nothing of a trial cut short by Ctrl-C (idempotent).

    Optuna logs a failed trial from ``optuna.study._optimize``, with the
    traceback of the exception; for a KeyboardInterrupt that is noise beside the
    command's own line. Other failures are still reported.
    """
    log = logging.getLogger("optuna.study._optimize")
    if _TRIAL_FILTER not in log.filters:
        log.addFilter(_TRIAL_FILTER)


# --- the executors ----------------------------------------------------------------------------
def _map_pool(fn: Callable, tasks: Sequence[tuple], done: Callable[[Any], None],
              workers: int) -> None:  # fmt: skip
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=max(1, min(workers, len(tasks))),
                               initializer=worker_init,
                               initargs=(os.getpid(), proc_start(os.getpid())))  # fmt: skip
    try:
        with sigint_blocked():
            futs = [pool.submit(fn, *t) for t in tasks]
        for f in as_completed(futs):
            done(f.result())
    except BaseException as exc:
        with cleanup_shielded():
            procs = list((getattr(pool, "_processes", None) or {}).values())
            manager = getattr(pool, "_executor_manager_thread", None)  # shutdown drops it
            results = getattr(pool, "_result_queue", None)
            pool.shutdown(wait=False, cancel_futures=True)
            stop_processes(procs)
            _forget_manager(manager, results)
        if isinstance(exc, BrokenProcessPool):
            raise RuntimeError(f"a worker process died ({exc}); the finished runs are saved: "
                               "run the same command to resume") from None  # fmt: skip
        raise
    pool.shutdown(wait=True)


def _forget_manager(thread: threading.Thread | None, results: Any = None) -> None:
    """Let a stopped pool's manager thread end, and take it off Python's exit hook.

    Two things kept an interrupted command from ending, or made it print more than its
    one line, both after its workers were killed:

    - A worker killed while it was sending a result (a run's arrays: megabytes, many
      pipe-fulls) leaves the manager thread in ``recv`` of a message that never comes
      whole; this process holds the result pipe's write end too, so no end of file
      comes either, and the interpreter waited for the (non-daemon) thread at exit for
      ever (once in CI: the line printed, then no exit; reproduced with two workers
      returning 300 MB each, 3 of 3 hung). Our write end is closed here: with the
      workers dead, the read ends with ``EOFError`` and the thread ends as for a
      broken pool.
    - Python 3.11's exit hook (``concurrent.futures.process._python_exit``) writes to
      every registered manager's wake-up pipe, which the ended manager has closed; it
      printed "Exception ignored in: <module 'threading'> ... OSError: [Errno 9] Bad
      file descriptor" (2 of 5 interrupted reproductions; once in CI beside CPU hogs).
      The thread needs no wake-up (it sees its workers' deaths through their
      sentinels), so it is taken off the hook, then joined.

    The thread and the queue are read before ``shutdown``, which sets the pool's
    attributes to None. Private names, so every step may fail quietly.

    Parameters
    ----------
    thread : threading.Thread or None
        The pool's ``_executor_manager_thread``.
    results : multiprocessing.queues.SimpleQueue, optional
        The pool's ``_result_queue``.
    """
    if thread is None:
        return
    with contextlib.suppress(Exception):
        from concurrent.futures import process

        process._threads_wakeups.pop(thread, None)
    if results is not None:
        with contextlib.suppress(Exception):
            results._writer.close()
    with contextlib.suppress(Exception):
        thread.join(2.0)


def _map_dask(fn: Callable, tasks: Sequence[tuple], done: Callable[[Any], None],
              scheduler: str, workers: int | None) -> None:  # fmt: skip
    import logging

    distributed = require("distributed", "dist", f"scheduler {scheduler!r} (Dask)")
    cluster = client = None
    futs: list = []
    try:
        # Ctrl-C is for this process, which closes the cluster: the worker processes started
        # now inherit an ignored SIGINT (their event loops then install no handler of their own)
        with sigint_ignored():
            if scheduler == "local":
                cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    dashboard_address=":0",  # a free port: 8787 may be another cluster's
                    silence_logs=logging.ERROR,
                )  # fmt: skip
                client = distributed.Client(cluster)
            else:
                client = distributed.Client(scheduler)
        futs = client.map(fn, *(list(col) for col in zip(*tasks, strict=True)), pure=False)
        # the results come through the cluster's thread: this one only waits on a queue, so
        # that a Ctrl-C never lands inside Dask's own synchronisation
        for _f, result in distributed.as_completed(futs, with_results=True):
            done(result)
    except BaseException as exc:
        with cleanup_shielded():
            for name in ("distributed", "tornado"):  # its complaints about the tasks cut short
                logging.getLogger(name).setLevel(logging.CRITICAL)
            if cluster is None and client is not None:  # a remote cluster drops them
                with contextlib.suppress(Exception):
                    client.cancel(futs)
            # a Ctrl-C or a SIGTERM: be quick; a task's error: close as on success
            _close_dask(client, cluster, timeout=60 if isinstance(exc, Exception) else 2)
        raise
    # Done: wait for the cluster to close. On a busy machine 2 s was not always enough, and a
    # cluster left half-closed warned (ResourceWarning) when it was collected, later, in
    # whatever code then ran (seen in a test run beside other work, 2026-12-25).
    _close_dask(client, cluster, timeout=60)


def _close_dask(client: Any, cluster: Any, timeout: float) -> None:
    if client is not None:
        with contextlib.suppress(Exception):
            client.close(timeout=timeout)
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close(timeout=timeout)


def map_tasks(fn: Callable, tasks: Sequence[tuple], done: Callable[[Any], None], *,
              scheduler: str | None = None, workers: int | None = None) -> None:  # fmt: skip
    """Call ``fn(*task)`` for every task, and ``done(result)`` in this process as each ends.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers).
    tasks : sequence of tuple
        The arguments of each call.
    done : callable
        Receives each result, in the order they finish.
    scheduler : None, "serial", "local" or "tcp://host:port"
        None: a process pool of ``workers`` (default all cores; in this process
        if that is 1). "serial": in this process. "local": a Dask LocalCluster
        of ``workers``. An address: that Dask cluster.
    workers : int, optional
        Processes of the pool or of the LocalCluster.

    Raises
    ------
    RuntimeError
        If a pool worker dies.
    MissingExtraError
        If Dask is asked for and not installed.
    """
    if not tasks:
        return
    n_workers = workers or os.cpu_count() or 1
    if scheduler == "serial" or (scheduler is None and n_workers == 1):
        for t in tasks:
            done(fn(*t))
    elif scheduler is None:
        _map_pool(fn, tasks, done, n_workers)
    else:
        _map_dask(fn, tasks, done, scheduler, workers)
