"""Sweeps and Monte Carlo runs: a TOML (or Python) description, a plan, and its execution.

A sweep is the cartesian product of its *grid* axes, each point repeated
``runs`` times with fresh random draws: of its *random* axes, of the robot's
parameter perturbation, of the disturbance scaling and of the initial error.
Every run has its own seed, derived from the sweep's seed and the run's index,
so that a run gives the same result wherever and whenever it is executed.

Execution is local (a process pool over all cores) or on a Dask cluster
(``scheduler="local"`` starts a LocalCluster, ``"tcp://host:port"`` connects
to one). Each finished run is written at once, atomically, as one JSON file
under ``out/runs/``; a rerun skips the runs already there, so an interrupted
sweep resumes with the same command. The tidy table ``out/results.parquet``
(CSV without pyarrow) is assembled from those files at the end.

What keeps runs from being lost or mixed:

- ``out/sweep.json`` holds the resolved description and its fingerprint (a
  SHA-256 of it). A rerun into the same folder with a different description
  is refused, with the keys that differ; ``restart=True`` (``--restart``)
  discards the old runs instead.
- ``out/.fosmc.lock`` is held (``flock``) while a sweep runs: a second sweep
  into the same folder is refused at once.
- Each run file holds the hash of its run's spec (the fingerprint, the seed,
  the draws) and a checksum of its content. A stray, truncated, edited or
  foreign file is named in a :class:`SweepWarning` and never counted; a run
  whose file is bad is run again.
- A run whose trace or file cannot be written is not committed at all, so
  that a rerun does it again; the sweep then ends with
  :class:`SweepIncomplete`.
- Pool workers ignore Ctrl-C (the parent stops them at once) and die with
  their parent, however it dies.

TOML layout (every key optional unless marked)::

    [sweep]
    runs = 10            # repetitions per grid point
    seed = 0
    metrics = ["rms", "peak_torque", "chattering", "control_effort", "settling_time"]
    engine = "simulate"  # or "auto": a task's runs on the vectorised lane engine, to rounding

    [controller]
    name = "AFoFxNTSM"   # required, a registered controller
    gains = { delta4 = 40.0 }          # base gains over .paper()

    [robot]
    name = "Puma560"     # or "Puma560Corke", or a URDF: a path, "ur5", "panda", "puma560"
    perturbation = 0.2   # each inertial and gravity constant scaled by U(1-p, 1+p)
    viscous = [0.0, 0.0, 0.0]          # joint friction of the true plant, one value per joint
    coulomb = [0.0, 0.0, 0.0]

    [scenario]
    name = "paper"       # or "joint_sinusoid"; default: "paper" for a 3-joint arm
    case = 2
    horizon = 10.0       # an integer multiple of dt
    dt = 1e-4
    control_dt = 1e-3
    disturbance_scale = [0.5, 1.5]     # a number, or a [low, high] uniform range
    uncertainty_scale = 1.0
    initial_error = 0.05               # q(0) = scenario q(0) + U(-e, e) per joint, rad
    q_bound = 10.0

    [axes]               # over any gain of the controller
    alpha = [0.5, 0.7, 0.9]                         # grid
    delta4 = { low = 10.0, high = 100.0, log = true }   # random; log is true or false

A gain's value has the type of its ``.paper()`` value: a number (never a
boolean or a string), a string, or an array of numbers. The joint sinusoid
has no ``scenario.case``, disturbance or uncertainty, whose keys are then
refused. ``fosmc tune`` reads the same layout with a ``[tune]`` section, and
refuses the keys that only a Monte Carlo uses (see :mod:`fosmc.experiments.tune.search`).

The parts live in their own modules: :mod:`~fosmc.experiments.sweep.config` (the
schema and its validation), :mod:`~fosmc.experiments.sweep.toml_file` (the file
layout), :mod:`~fosmc.experiments.sweep.plan` (the runs and their draws),
:mod:`~fosmc.experiments.runs.executors` (serial, pool, Dask),
:mod:`~fosmc.experiments.runs.runfiles` (fingerprint and run files) and
:mod:`~fosmc.experiments.sweep.tables` (the rows and the table). This module runs
a sweep, and gathers their public names.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ... import control, metrics
from ..._io import atomic_save_path, folder_lock
from ...sim import Bounds, Drive, SimulationDiverged
from ...sim.many import Run, RunSummary, simulate_many
from ..runs.ownership import check_study_folder
from ..runs.runfiles import (
    check_fingerprint,
    clear_folder,
    config_dict,
    fingerprint,
    remove_temps,
    scan_runs,
)
from ..runs.runner import Executor, run_pending
from .config import Sweep
from .plan import RunSpec, run_setup
from .tables import write_table

__all__ = ["SweepIncomplete", "run_many", "run_one", "run_sweep"]


class SweepIncomplete(RuntimeError):
    """Some runs could not be saved; the others are, and a rerun does the missing ones."""


# a metric -> the accumulator of fosmc.sim.many.RunSummary that holds it (the whole run,
# fosmc.metrics.WINDOWS[2]; settling in the band 1e-2 rad); iae is not accumulated
ACCUMULATED = {
    "rms": lambda s: s.rms[2],
    "peak_torque": lambda s: s.peak_tau[2],
    "chattering": lambda s: s.chattering[2],
    "control_effort": lambda s: [s.effort[2]],
    "settling_time": lambda s: s.settling,
}


def _metrics(sw: Sweep, res: Any) -> dict[str, float]:
    row = {}
    for m in sw.metrics:
        if isinstance(res, RunSummary):
            v = ACCUMULATED[m](res)
        elif m == "settling_time":
            v = metrics.settling_time(res, 1e-2)
        elif m == "control_effort":
            v = [metrics.control_effort(res)]
        else:
            v = getattr(metrics, m)(res)
        v = np.atleast_1d(v)
        if v.size == 1:
            row[m] = float(v[0])
        else:
            for j, x in enumerate(v):
                row[f"{m}.q{j + 1}"] = float(x)
    return row


def _start(sw: Sweep, spec: RunSpec) -> tuple[dict, Run | None]:
    """The run's row so far and what to simulate (None if it raised: the row says why)."""
    row: dict[str, Any] = {"index": spec.index, "seed": spec.seed}
    row |= {f"gain.{k}": v for k, v in spec.gains.items()}
    row |= {"disturbance_scale": None, "uncertainty_scale": None}  # drawn when the run starts
    try:
        ctrl = control.get(sw.controller).paper().replace(**spec.gains)
        run = run_setup(sw, spec)
        row |= {"disturbance_scale": run.disturbance_scale,
                "uncertainty_scale": run.uncertainty_scale}  # fmt: skip
        return row, Run(
            run.plant,
            ctrl,
            run.scenario,
            nominal=run.nominal,
            drive=Drive(seed=spec.seed % (2**31)),
            bounds=Bounds(q=sw.q_bound),
        )
    except Exception as exc:  # a run that raises is recorded, the sweep goes on
        return row | _error(exc), None


def _error(exc: BaseException) -> dict[str, str]:
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__, limit=2))
    return {"status": "error", "message": f"{type(exc).__name__}: {exc} | {tb[-300:]}"}


def _end(sw: Sweep, spec: RunSpec, row: dict, res: Any, traces: Path | None) -> dict:
    """The row from the run's result (its trace saved), divergence or error."""
    if isinstance(res, SimulationDiverged):
        return row | {"status": "diverged", "message": str(res)}
    if isinstance(res, Exception):
        return row | _error(res)
    try:
        row |= _metrics(sw, res)
    except Exception as exc:  # a metric that raises is recorded, the sweep goes on
        return row | _error(exc)
    row["status"], row["message"] = "ok", ""
    if traces is not None and not isinstance(res, RunSummary):
        atomic_save_path(traces / f"run-{spec.index:06d}.npz", res.save)
    return row


def run_one(sw: Sweep, spec: RunSpec, traces: Path | None = None) -> dict:
    """Simulate one run; return its tidy row (parameters, seed, metrics, status).

    A run that diverges or raises is recorded in the row (``status``
    "diverged" or "error"). With ``traces``, the run's time series is saved
    there atomically as ``run-NNNNNN.npz``; if that write fails the
    ``OSError`` is raised, so that the run is not committed as done.

    Parameters
    ----------
    sw : Sweep
        The sweep.
    spec : RunSpec
        One run of its plan.
    traces : Path, optional
        The folder of the time series.

    Returns
    -------
    dict
        The run's row.
    """
    row = run_many(sw, [spec], traces)[0]
    if isinstance(row, OSError):
        raise row
    return row


def run_many(sw: Sweep, specs: list[RunSpec], traces: Path | None = None) -> list:
    """The rows of a batch of runs, simulated in one compiled call (:func:`run_one`'s rows).

    The sweep's ``many`` for the runner
    (:func:`fosmc.experiments.runs.runner.run_batch`): the runs go to
    :func:`fosmc.sim.many.simulate_many` on the sweep's ``engine``; with the
    default, the single run's loop, each row is the one :func:`run_one` gives,
    to the bit. On a batch engine, without traces to save and with only
    accumulated metrics (:data:`ACCUMULATED`), the runs keep no trace and their
    metrics are those accumulated as they ran (to rounding of NumPy's sums).

    Parameters
    ----------
    sw : Sweep
        The sweep.
    specs : list of RunSpec
        Runs of its plan.
    traces : Path, optional
        The folder of the time series.

    Returns
    -------
    list
        Per spec its row, or the ``OSError`` that kept its trace from being written.
    """
    starts = [_start(sw, s) for s in specs]
    todo = [i for i, (_, run) in enumerate(starts) if run is not None]
    # on a batch engine with no trace to save, the metrics accumulated as the runs go
    only = sw.engine != "simulate" and traces is None and set(sw.metrics) <= set(ACCUMULATED)
    got = simulate_many([starts[i][1] for i in todo], dt=sw.dt, control_dt=sw.control_dt,
                        errors="return", engine=sw.engine, metrics_only=only,
                        t_w=sw.horizon / 2)  # fmt: skip
    res = dict(zip(todo, got, strict=True))
    rows: list[Any] = []
    for i, (spec, (row, run)) in enumerate(zip(specs, starts, strict=True)):
        try:
            rows.append(row if run is None else _end(sw, spec, row, res[i], traces))
        except OSError as exc:
            rows.append(exc)
    return rows


def run_sweep(
    sw: Sweep,
    out: str | Path,
    *,
    executor: Executor | None = None,
    save_traces: bool = False,
    progress: Callable[[int, int], None] | None = None,
    restart: bool = False,
    log: Callable[[str], None] | None = None,
) -> Path:
    """Execute a sweep into ``out``; return the path of the tidy table.

    Parameters
    ----------
    sw : Sweep
        The sweep.
    out : path
        Output folder (``sweep.json``, ``runs/`` per-run files,
        ``results.parquet`` or ``.csv``). A folder of the same sweep resumes;
        one of another sweep is refused (see ``restart``).
    executor : Executor, optional
        Where the runs go (:class:`~fosmc.experiments.runs.Executor`): default
        a process pool over all cores, 4 runs per task.
    save_traces : bool
        Also store each run's full time series under ``out/traces``.
    progress : callable, optional
        ``progress(done, total)`` at the start and after each finished batch.
    restart : bool
        Discard the folder's runs (of whatever sweep) and start over.
    log : callable, optional
        Receives one-line notes, such as how many runs a resumed sweep had done.

    Returns
    -------
    Path
        The tidy table, ``out/results.parquet`` (``.csv`` without pyarrow).

    Raises
    ------
    ConfigChangedError
        If ``out`` holds runs of another sweep (and not ``restart``).
    FolderBusyError
        If another sweep is running into ``out``.
    SweepIncomplete
        If some runs could not be saved (the table holds the others).
    MissingExtraError
        If the Dask scheduler is asked for without the ``dist`` extra.

    Warns
    -----
    SweepWarning
        For each file of ``out/runs`` that is not a valid run of this sweep
        (stray, truncated, edited or another sweep's); it is not counted.
    """
    from ..._validation import check_type

    check_type("sw", sw, Sweep, "a fosmc.experiments.sweep.Sweep")
    executor = Executor() if executor is None else executor
    check_type("executor", executor, Executor, "a fosmc.experiments.runs.Executor or None")
    out = Path(out)
    check_study_folder(out, "sweep", restart=restart)  # before the folder or its lock is made
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out, "fosmc sweep"):
        runs = out / "runs"
        if restart:
            clear_folder(out, "sweep")
        has_runs = runs.is_dir() and any(runs.glob("run-*.json"))
        fp = fingerprint(sw)
        check_fingerprint(out, "sweep", config_dict(sw), has_runs, "runs")
        runs.mkdir(exist_ok=True)
        if save_traces:
            (out / "traces").mkdir(exist_ok=True)
        remove_temps(out)
        specs = sw.plan()
        total = len(specs)
        n_done = len(scan_runs(out, specs, fp)[0])
        if n_done and log is not None:
            log(f"resuming: {n_done} of {total} runs already done in {out}")
        traces = out / "traces" if save_traces else None
        outcome = run_pending(partial(run_one, sw, traces=traces), specs, out, fp, executor,
                              progress=progress,
                              many=partial(run_many, sw, traces=traces))  # fmt: skip
        unsaved = [(i, msg) for i, _, msg in outcome.failed]
        good, _ = scan_runs(out, specs, fp)  # the files are the truth
        table = write_table(out, [good[i] for i in sorted(good)])
        if len(good) < total:
            first = f" (first: run {unsaved[0][0]}: {unsaved[0][1]})" if unsaved else ""
            raise SweepIncomplete(
                f"{total - len(good)} of {total} runs could not be saved{first}; {table} holds "
                f"the other {len(good)}; run the same command to do the missing runs"
            )
    return table
