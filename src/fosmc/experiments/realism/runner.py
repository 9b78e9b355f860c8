"""The runs of the realism study: their plan, one run, and the resumable execution.

It reuses the sweep machinery: :func:`fosmc.experiments.runs.executors.map_tasks`
(serial, process pool or Dask) and the run files of
:mod:`fosmc.experiments.runs.runfiles` (a fingerprint of the study's configuration
in ``realism-study.json``, one hashed and checksummed ``runs/run-NNNNNN.json``
per finished run, written atomically). A killed study, run again, finds the
files of the runs it finished and repeats none of them.

A run that diverges is a result (``status`` "diverged", with the time and the
reason), committed like any other. A run that raises anything else is
"error": it is not committed, so that a later run tries again, and the report
lists it.
"""

from __future__ import annotations

import dataclasses
import functools
import traceback
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ... import metrics
from ...sim import SimulationDiverged
from ...sim.many import Run, simulate_many
from ...sim.platform import compile_platform
from . import conditions as cd
from .controllers import Entry
from .traces import save_trace, trace_path

__all__ = ["KEEP", "TRACED", "RunSpec", "job", "plan", "run_many", "run_one", "saturation"]

# the statuses a run file is written for; a run that raised is attempted again on a rerun
KEEP = ("ok", "diverged")

# (condition, controller) pairs whose first replicate keeps a decimated trace for the figures
TRACED = {
    ("torque_100", "case2/AFoFxNTSM/paper"), ("torque_100", "case2/ATDENTSM/paper"),
    ("torque_50", "case2/AFoFxNTSM/paper"), ("torque_50", "case2/ATDENTSM/paper"),
    ("encoder", "case2/AFoFxNTSM/paper"), ("encoder", "case2/ATDENTSM/paper"),
    ("ideal", "case2/AFoFxNTSM/paper"), ("ideal", "case2/ATDENTSM/paper"),
}  # fmt: skip
TRACE_POINTS = 4000


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: a controller under a condition, one replicate (JSON-serialisable).

    Parameters
    ----------
    index : int
        Its index in the plan.
    condition : str
        The condition's key.
    entry : str
        The controller entry's key.
    replicate : int
        0 for a deterministic condition; 0..seeds-1 for a random one.
    seed : int
        The seed of its draws (the same for every controller: common random numbers).
    trace : bool
        Keep a decimated time series for the figures.
    """

    index: int
    condition: str
    entry: str
    replicate: int
    seed: int
    trace: bool = False


def _seed(base: int, condition: str, replicate: int) -> int:
    key = zlib.crc32(condition.encode())
    return int(np.random.SeedSequence([base, key, replicate]).generate_state(1)[0])


def plan(conds: list[cd.Condition], entries: list[Entry], seeds: int, base_seed: int) -> list[
        RunSpec]:  # fmt: skip
    """Every run, condition by condition, in a fixed order.

    Parameters
    ----------
    conds : list of Condition
        The conditions.
    entries : list of Entry
        The controllers.
    seeds : int
        Replicates of each random condition, >= 1.
    base_seed : int
        The study's seed.

    Returns
    -------
    list of RunSpec
    """
    out: list[RunSpec] = []
    for c in conds:
        for rep in range(seeds if c.random else 1):
            for e in entries:
                out.append(RunSpec(len(out), c.key, e.key, rep, _seed(base_seed, c.key, rep),
                                   rep == 0 and (c.key, e.key) in TRACED))  # fmt: skip
    return out


def saturation(tau: np.ndarray, tau_max: np.ndarray | None) -> np.ndarray:
    """Fraction of the samples at which each joint's torque is at its limit.

    Parameters
    ----------
    tau : ndarray, shape (N, n)
        The applied torque.
    tau_max : ndarray, shape (n,), or None
        The limits (None: no saturation, all zeros).

    Returns
    -------
    ndarray, shape (n + 1,)
        Per joint, then for any joint.
    """
    n = tau.shape[1]
    if tau_max is None:
        return np.zeros(n + 1)
    at = np.abs(tau) >= np.asarray(tau_max) * (1.0 - 1e-9)
    return np.concatenate([at.mean(axis=0), [np.any(at, axis=1).mean()]])


def _row(res: Any, setup: cd.RunSetup, t_w: float) -> dict[str, Any]:
    m: dict[str, Any] = {"status": "ok", **metrics.summary(res, t_w)}
    qd_ref = setup.reference.reference_at(res.time)[0]
    e = res.q - qd_ref  # against q_d (differs from res.error only with a blended start)
    start = res.time < t_w
    m["rms_startup_qd"] = float(np.mean(np.sqrt(np.mean(e[start] ** 2, axis=0))))
    m["max_err_second_half"] = float(np.max(np.abs(e[res.time > res.time[-1] / 2])))
    sat = saturation(res.tau, setup.tau_max)
    m["saturated"] = [float(x) for x in sat[:-1]]
    m["saturated_any"] = float(sat[-1])
    m["saturated_seconds"] = float(sat[-1] * res.time[-1])
    g = res.adaptive
    if g.shape[1]:
        half = g[g.shape[0] // 2]
        m["l_hat_growth"] = float(np.max((g[-1] - half) / np.maximum(np.abs(g[-1]), 1e-300)))
        m["l_hat_final"] = [float(x) for x in g[-1]]
    return m


def _save_trace(path: Path, res: Any, setup: cd.RunSetup, spec: RunSpec, study: str) -> None:
    k = max(1, res.time.size // TRACE_POINTS)
    qd_ref = setup.reference.reference_at(res.time[::k])[0]
    lim = setup.tau_max
    lim = np.full(res.tau.shape[1], np.inf) if lim is None else np.asarray(lim)
    arrays = {"time": res.time[::k], "error": res.q[::k] - qd_ref, "tau": res.tau[::k],
              "tau_max": lim}  # fmt: skip
    save_trace(path, spec, study, arrays)


def _start(spec: RunSpec, entry: Entry, cond: cd.Condition, horizon: float, dt: float) -> tuple[
        dict, cd.RunSetup | None, Run | None]:  # fmt: skip
    """The run's row so far, its setup and what to simulate (None, None if it raised)."""
    row: dict[str, Any] = {"index": spec.index, "condition": spec.condition, "entry": spec.entry,
                           "replicate": spec.replicate, "seed": spec.seed}  # fmt: skip
    try:
        st = cd.setup(cond, entry.case, horizon, dt, spec.seed)
        row["payload"] = st.payload
        run = Run(st.plant, entry.controller(), st.scenario, nominal=st.nominal, **st.kwargs)
    except Exception as exc:  # recorded, the study goes on
        return row | _error(exc), None, None
    return row, st, run


def _error(exc: BaseException) -> dict[str, Any]:
    tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__, limit=3))
    return {"status": "error", "message": f"{type(exc).__name__}: {exc} | {tb[-400:]}"}


def _end(row: dict, st: cd.RunSetup, out: Any, spec: RunSpec, t_w: float,
         traces: Path | None, study: str) -> dict:  # fmt: skip
    """The row of a run from its result, divergence or error; its trace saved if it keeps one."""
    if isinstance(out, SimulationDiverged):
        return row | {"status": "diverged", "message": str(out), "t_diverged": out.time,
                      "reason": out.reason}  # fmt: skip
    if isinstance(out, Exception):
        return row | _error(out)
    row |= _row(out, st, t_w)
    if spec.trace and traces is not None:
        _save_trace(trace_path(traces, spec), out, st, spec, study)
    return row


def run_one(spec: RunSpec, entry: Entry, cond: cd.Condition, horizon: float, dt: float,
            t_w: float, traces: Path | None = None, study: str = "") -> dict:  # fmt: skip
    """Simulate one run and return its row; a divergence is recorded, never raised.

    Parameters
    ----------
    spec : RunSpec
        The run.
    entry : Entry
        Its controller.
    cond : Condition
        Its condition.
    horizon, dt : float
        Simulated time and plant step, s.
    t_w : float
        End of the start-up window, s.
    traces : Path, optional
        Folder for the trace of a ``spec.trace`` run.
    study : str
        The study's fingerprint, recorded in the trace (:mod:`.traces`).

    Returns
    -------
    dict
        ``index``, ``condition``, ``entry``, ``replicate``, ``seed``, ``payload``,
        ``status`` ("ok", "diverged", "error") and the metrics.

    Raises
    ------
    OSError
        If its trace could not be written (the run is then not committed).
    """
    row = run_many([spec], {entry.key: entry}, horizon, dt, t_w, traces, study,
                   conds={spec.condition: cond}, stamp=False)[0]  # fmt: skip
    if isinstance(row, OSError):  # its trace could not be written
        raise row
    return row


def run_many(specs: list[RunSpec], entries: dict[str, Entry], horizon: float, dt: float,
             t_w: float, traces: Path | None = None, study: str = "", *,
             conds: dict[str, cd.Condition] | None = None, stamp: bool = True,
             engine: str = "simulate") -> list:  # fmt: skip
    """The rows of a batch of runs, simulated together where they share a loop.

    The study's ``many`` for the runner (:func:`fosmc.experiments.runs.runner.run_batch`):
    the runs go to :func:`fosmc.sim.many.simulate_many` (by default on the
    single run's loop, so that each row is :func:`run_one`'s, to the bit).

    Parameters
    ----------
    specs : list of RunSpec
        The runs.
    entries : dict
        Entry key -> Entry.
    horizon, dt, t_w : float
        Simulated time, plant step and end of the start-up window, s.
    traces : Path, optional
        Folder for the traces of the traced runs.
    study : str
        The study's fingerprint, recorded in each trace.
    conds : dict, optional
        Condition key -> Condition; default :func:`.conditions.condition` of each.
    stamp : bool, default True
        Add ``platform`` to each row (as :func:`job`).
    engine : str, default "simulate"
        :func:`~fosmc.sim.many.simulate_many`'s engine (the study's setting).

    Returns
    -------
    list
        Per spec its row, or the ``OSError`` that kept its trace from being written.
    """
    conds = conds or {}
    starts = [_start(s, entries[s.entry], conds.get(s.condition) or cd.condition(s.condition),
                     horizon, dt) for s in specs]  # fmt: skip
    todo = [i for i, (_, _, run) in enumerate(starts) if run is not None]
    outs = dict(zip(todo, simulate_many([starts[i][2] for i in todo], errors="return",
                                           engine=engine),
                    strict=True))  # fmt: skip
    rows: list[Any] = []
    for i, (spec, (row, st, _)) in enumerate(zip(specs, starts, strict=True)):
        try:
            row = row if st is None else _end(row, st, outs[i], spec, t_w, traces, study)
        except OSError as exc:  # its trace: the run is not committed, a rerun does it again
            rows.append(exc)
            continue
        if stamp:
            row["platform"] = _platform()
        rows.append(row)
    return rows


@functools.cache
def _platform() -> str:
    """This process's compile platform fingerprint (fixed for the life of the process)."""
    return compile_platform()["fingerprint"]


def job(spec: RunSpec, entries: dict[str, Entry], horizon: float, dt: float, t_w: float,
        traces: Path | None, study: str = "") -> dict:  # fmt: skip
    """The study's job for the runner: one run's row, stamped with this worker's platform.

    :func:`run_many` of one run; the row has ``platform``, the compile
    platform's fingerprint of the worker that ran it (a cluster may mix machines).

    Parameters
    ----------
    spec : RunSpec
        The run.
    entries, horizon, dt, t_w, traces, study
        As for :func:`run_many`.

    Returns
    -------
    dict

    Raises
    ------
    OSError
        If its trace could not be written.
    """
    row = run_many([spec], entries, horizon, dt, t_w, traces, study)[0]
    if isinstance(row, OSError):
        raise row
    return row
