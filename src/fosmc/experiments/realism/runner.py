"""The runs of the realism study: their plan, one run, and the resumable execution.

It reuses the sweep machinery: :func:`fosmc.experiments.executors.map_tasks`
(serial, process pool or Dask) and the run files of
:mod:`fosmc.experiments.runfiles` (a fingerprint of the study's configuration
in ``runs/realism.json``, one hashed and checksummed ``runs/run-NNNNNN.json``
per finished run, written atomically). A killed study, run again, finds the
files of the runs it finished and repeats none of them.

A run that diverges is a result (``status`` "diverged", with the time and the
reason), committed like any other. A run that raises anything else is
"error": it is not committed, so that a later run tries again, and the report
lists it.
"""

from __future__ import annotations

import dataclasses
import traceback
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ... import metrics
from ..._io import atomic_save_path, atomic_write_text
from ...sim import SimulationDiverged
from ...sim.platform import compile_platform
from ...simulation import simulate
from ..executors import map_tasks
from ..runfiles import run_file, scan_runs, warn_problems
from . import conditions as cd
from .controllers import Entry

__all__ = ["TRACED", "RunSpec", "plan", "run_batch", "run_one", "run_specs", "saturation"]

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


def _save_trace(path: Path, res: Any, setup: cd.RunSetup) -> None:
    k = max(1, res.time.size // TRACE_POINTS)
    qd_ref = setup.reference.reference_at(res.time[::k])[0]
    lim = setup.tau_max
    lim = np.full(res.tau.shape[1], np.inf) if lim is None else np.asarray(lim)

    def save(p: Path) -> None:
        np.savez(p, time=res.time[::k], error=res.q[::k] - qd_ref, tau=res.tau[::k],
                 tau_max=lim)  # fmt: skip

    atomic_save_path(path, save)


def run_one(spec: RunSpec, entry: Entry, cond: cd.Condition, horizon: float, dt: float,
            t_w: float, traces: Path | None = None) -> dict:  # fmt: skip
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

    Returns
    -------
    dict
        ``index``, ``condition``, ``entry``, ``replicate``, ``seed``, ``payload``,
        ``status`` ("ok", "diverged", "error") and the metrics.
    """
    row: dict[str, Any] = {"index": spec.index, "condition": spec.condition, "entry": spec.entry,
                           "replicate": spec.replicate, "seed": spec.seed}  # fmt: skip
    try:
        st = cd.setup(cond, entry.case, horizon, dt, spec.seed)
        row["payload"] = st.payload
        res = simulate(st.plant, entry.controller(), st.scenario, nominal=st.nominal, **st.kwargs)
    except SimulationDiverged as exc:
        return row | {"status": "diverged", "message": str(exc), "t_diverged": exc.time,
                      "reason": exc.reason}  # fmt: skip
    except Exception as exc:  # recorded, the study goes on
        msg = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)[-400:]}"
        return row | {"status": "error", "message": msg}
    row |= _row(res, st, t_w)
    if spec.trace and traces is not None:
        _save_trace(traces / f"run-{spec.index:06d}.npz", res, st)
    return row


def run_batch(specs: list[RunSpec], entries: dict[str, Entry], horizon: float, dt: float,
              t_w: float, out: str, fp: str) -> dict:  # fmt: skip
    """Run a batch (in a worker) and commit each ok or diverged run at once, atomically.

    Parameters
    ----------
    specs : list of RunSpec
        The batch.
    entries : dict
        Entry key -> Entry.
    horizon, dt, t_w : float
        Simulated time, plant step and end of the start-up window, s.
    out : str
        The study's folder.
    fp : str
        The study's fingerprint.

    Returns
    -------
    dict
        ``{"done": [index...], "skipped": [(index, status, message)...]}``.
    """
    out_p = Path(out)
    done, skipped = [], []
    here = compile_platform()["fingerprint"]  # this worker's: a cluster may mix machines
    for spec in specs:
        row = run_one(spec, entries[spec.entry], cd.condition(spec.condition), horizon, dt,
                      t_w, out_p / "traces")  # fmt: skip
        if row["status"] not in ("ok", "diverged"):
            skipped.append((spec.index, row["status"], row.get("message", "")))
            continue
        row["platform"] = here
        atomic_write_text(out_p / "runs" / f"run-{spec.index:06d}.json", run_file(fp, spec, row))
        done.append(spec.index)
    return {"done": done, "skipped": skipped}


def run_specs(
    specs: list[RunSpec],
    entries: list[Entry],
    horizon: float,
    dt: float,
    t_w: float,
    out: Path,
    fp: str,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int = 4,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Run what is not done yet; return the counts and the skipped runs.

    The caller holds the folder's lock and has checked the fingerprint.

    Parameters
    ----------
    specs : list of RunSpec
        The plan.
    entries : list of Entry
        The controllers.
    horizon, dt, t_w : float
        Simulated time, plant step and end of the start-up window, s.
    out : Path
        The study's folder (``runs/``, ``traces/``).
    fp : str
        The fingerprint.
    scheduler, workers
        As for :func:`fosmc.experiments.executors.map_tasks`.
    batch_size : int
        Runs per task.
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    dict
        ``total``, ``done_before``, ``executed`` (runs simulated now), ``skipped``.
    """  # fmt: skip
    (out / "runs").mkdir(parents=True, exist_ok=True)
    (out / "traces").mkdir(exist_ok=True)
    good, problems = scan_runs(out, specs, fp)
    warn_problems(out / "runs", problems)
    todo = [s for s in specs if s.index not in good]
    total, n_done = len(specs), len(specs) - len(todo)
    before = n_done
    if progress:
        progress(n_done, total)
    skipped: list = []
    executed = 0

    def finished(result: dict) -> None:
        nonlocal n_done, executed
        n_done += len(result["done"]) + len(result["skipped"])
        executed += len(result["done"]) + len(result["skipped"])
        skipped.extend(result["skipped"])
        if progress:
            progress(n_done, total)

    by_key = {e.key: e for e in entries}
    batches = [todo[i : i + batch_size] for i in range(0, len(todo), batch_size)]
    tasks = [(b, by_key, horizon, dt, t_w, str(out), fp) for b in batches]
    map_tasks(run_batch, tasks, finished, scheduler=scheduler, workers=workers)
    return {"total": total, "done_before": before, "executed": executed, "skipped": skipped}
