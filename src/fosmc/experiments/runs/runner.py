"""The study runner: what is not done yet, run through one executor, committed as run files.

A study declares its runs (specs, each with an ``index``), a pure job
``job(spec) -> row`` (a module-level function, or a :func:`functools.partial`
of one, so that it pickles to a worker) and what to do with the rows. It may
also give ``many(specs) -> rows``, which runs a whole batch at once (through
:func:`fosmc.sim.many.simulate_many`: one compiled call for the runs that
share a loop), and a ``group(spec)`` key, so that a batch holds only runs of
one group (of one law, say).
:func:`run_pending` does the rest, the same way for every study:

1. it reads the folder's run files (:func:`~fosmc.experiments.runs.runfiles.scan_runs`):
   a run whose file is valid for this study's fingerprint is done, whatever
   ran it (another process, an interrupted session, another machine);
2. it hands the others out in batches (of one group each) through one executor
   (:func:`~fosmc.experiments.runs.executors.map_tasks`: this process, a
   process pool, or a Dask cluster);
3. each worker commits each finished run at once, atomically, as
   ``runs/run-NNNNNN.json`` (hashed with the fingerprint), so that a killed
   study loses at most the runs in flight.

The rows are the same for the same specs whatever the executor, the number of
workers or the batch size: each run's seed is in its spec, and the files, not
the order in which they came back, are the result; ``many`` must give the
rows that ``job`` gives, run by run (``tests/experiments/runs/test_runner.py``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable, Sequence
from pathlib import Path
from typing import Any

from ..._extras import require
from ..._io import atomic_write_text
from ..._validation import check_int
from .executors import map_tasks
from .runfiles import run_file, scan_runs, warn_problems

__all__ = ["Executor", "Outcome", "batches_of", "run_batch", "run_pending"]


@dataclasses.dataclass(frozen=True)
class Executor:
    """Where a study's runs go: this process, a process pool, or a Dask cluster.

    Parameters
    ----------
    scheduler : None, "serial", "local" or "tcp://host:port"
        None: a process pool of ``workers`` (default all cores; this process if
        that is 1). "serial": this process. "local": a Dask LocalCluster of
        ``workers``. An address: that Dask cluster (``workers`` does not apply).
    workers : int, optional
        Processes of the pool or of the LocalCluster, >= 1.
    batch_size : int, default 4
        Runs per task, >= 1.

    Raises
    ------
    TypeError, ValueError
        If an option is of the wrong type or out of range.
    MissingExtraError
        If a Dask scheduler is asked for without the ``dist`` extra.
    """

    scheduler: str | None = None
    workers: int | None = None
    batch_size: int = 4

    def __post_init__(self) -> None:
        if self.workers is not None:
            object.__setattr__(self, "workers", check_int("workers", self.workers, 1))
        object.__setattr__(self, "batch_size", check_int("batch_size", self.batch_size, 1))
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise TypeError(f"scheduler must be None or a string, got {self.scheduler!r}")
        if self.remote and self.workers is not None:
            raise ValueError("workers does not apply to a remote Dask cluster, whose workers "
                             "are its own")  # fmt: skip
        if self.scheduler == "local" or self.remote:
            require("distributed", "dist", f"scheduler {self.scheduler!r} (Dask)")

    @property
    def remote(self) -> bool:
        """Whether the scheduler is a remote Dask cluster's address.

        Returns
        -------
        bool
        """
        return self.scheduler not in (None, "serial", "local")

    def map(self, fn: Callable, tasks: Sequence[tuple], done: Callable[[Any], None]) -> None:
        """``done(fn(*task))`` for every task, through this executor.

        Parameters
        ----------
        fn : callable
            A module-level function (it is pickled to the workers).
        tasks : sequence of tuple
            The arguments of each call.
        done : callable
            Receives each result in this process, in the order they finish.
        """
        map_tasks(fn, tasks, done, scheduler=self.scheduler, workers=self.workers)


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What :func:`run_pending` did.

    Attributes
    ----------
    total : int
        Runs of the plan.
    done_before : int
        Runs already committed when it started.
    executed : int
        Runs attempted now.
    failed : list of (int, str, str)
        ``(index, status, message)`` of each run attempted now and not committed
        (a status the study does not keep, or a file that could not be written);
        a rerun attempts them again.
    """

    total: int
    done_before: int
    executed: int
    failed: list[tuple[int, str, str]]


def run_batch(job: Callable[[Any], dict], specs: Sequence[Any], folder: str, fp: str,
              keep: tuple[str, ...] | None,
              many: Callable[[Sequence[Any]], list] | None = None) -> dict:  # fmt: skip
    """Run a batch (in a worker) and commit each kept run at once, atomically.

    Parameters
    ----------
    job : callable
        ``job(spec) -> row``, the study's pure run function.
    specs : sequence
        The batch; each spec has an ``index``.
    folder : str
        The study's folder (its run files go to ``runs/``).
    fp : str
        The study's fingerprint, which each run file is hashed with.
    keep : tuple of str, optional
        The row statuses that are committed; None for every row.
    many : callable, optional
        ``many(specs) -> list``: the whole batch at once, per spec its row or
        the ``OSError`` that kept its trace from being written. Default: ``job``
        run by run.

    Returns
    -------
    dict
        ``{"done": [index, ...], "failed": [(index, status, message), ...]}``.
    """
    runs = Path(folder) / "runs"
    done, failed = [], []
    outs = many(specs) if many is not None else [None] * len(specs)
    for spec, out in zip(specs, outs, strict=True):
        try:
            if isinstance(out, OSError):
                raise out
            row = job(spec) if many is None else out
            status = str(row.get("status", ""))
            if keep is not None and status not in keep:
                failed.append((spec.index, status, str(row.get("message", ""))))
                continue
            atomic_write_text(runs / f"run-{spec.index:06d}.json", run_file(fp, spec, row))
        except OSError as exc:  # a trace or the run file could not be written
            where = f"{exc.filename}: " if exc.filename else ""
            failed.append((spec.index, "unsaved", f"{where}{exc.strerror or exc}"))
            continue
        done.append(spec.index)
    return {"done": done, "failed": failed}


def batches_of(todo: Sequence[Any], size: int,
               group: Callable[[Any], Hashable] | None = None) -> list[list[Any]]:  # fmt: skip
    """The runs to do, in batches of at most ``size``, each of one group.

    Parameters
    ----------
    todo : sequence
        The specs, in plan order.
    size : int
        Most specs per batch.
    group : callable, optional
        ``group(spec)``: a key; a batch holds specs of one key, in plan order.
        Default: one group.

    Returns
    -------
    list of list
    """
    groups: dict[Hashable, list[Any]] = {}
    for s in todo:
        groups.setdefault(None if group is None else group(s), []).append(s)
    return [g[i : i + size] for g in groups.values() for i in range(0, len(g), size)]


def run_pending(
    job: Callable[[Any], dict],
    specs: Sequence[Any],
    folder: Path,
    fp: str,
    executor: Executor,
    *,
    keep: tuple[str, ...] | None = None,
    progress: Callable[[int, int], None] | None = None,
    many: Callable[[Sequence[Any]], list] | None = None,
    group: Callable[[Any], Hashable] | None = None,
) -> Outcome:
    """Run every spec that has no valid run file in ``folder`` yet.

    The caller holds the folder's lock and has checked its fingerprint.

    Parameters
    ----------
    job : callable
        ``job(spec) -> row`` (picklable).
    specs : sequence
        The plan; each spec has an ``index``.
    folder : Path
        The study's folder; ``runs/`` is created in it.
    fp : str
        The study's fingerprint.
    executor : Executor
        Where the runs go.
    keep : tuple of str, optional
        The row statuses committed; default every row.
    progress : callable, optional
        ``progress(done, total)`` at the start and after each batch.
    many : callable, optional
        ``many(specs) -> list`` (picklable): a batch at once (:func:`run_batch`).
    group : callable, optional
        ``group(spec)``: batches hold specs of one key (:func:`batches_of`).

    Returns
    -------
    Outcome

    Warns
    -----
    SweepWarning
        For each file of ``runs/`` that is not a valid run of this study.
    """
    runs = Path(folder) / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    good, problems = scan_runs(folder, specs, fp)
    warn_problems(runs, problems)
    todo = [s for s in specs if s.index not in good]
    total, n_done = len(specs), len(specs) - len(todo)
    before = n_done
    if progress:
        progress(n_done, total)
    failed: list[tuple[int, str, str]] = []

    def finished(result: dict) -> None:
        nonlocal n_done
        n_done += len(result["done"]) + len(result["failed"])
        failed.extend(result["failed"])
        if progress:
            progress(n_done, total)

    batches = batches_of(todo, executor.batch_size, group)
    executor.map(run_batch, [(job, b, str(folder), fp, keep, many) for b in batches], finished)
    return Outcome(total, before, len(todo), failed)
