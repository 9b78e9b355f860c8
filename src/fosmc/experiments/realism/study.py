"""The whole study: settings, the resumable runs, the cells, and the report folder.

The output folder ``OUT`` holds the run files (``runs/``, ``traces/``) and the
report (``realism.md``, ``realism.html``, ``realism.json``, the figures and
``MANIFEST.json``). The runs are written into ``OUT`` as they finish, so that a
killed study resumes. Once every run is there, the report is built in a
staging folder beside ``OUT`` (the run files hard-linked into it) and the
staging folder is renamed into place, as ``fosmc reproduce`` does: a reader
never sees half a report, and a study killed while reporting leaves the
previous one as it was.

Only a folder that fosmc realism wrote is used
(:func:`fosmc.experiments.runs.ownership.check_own_folder`): absent, empty,
or signed by its ``MANIFEST.json`` or its ``realism-study.json``, and holding
nothing but the files they list (in ``runs/`` and ``traces/`` only run files
and traces); anything else is refused before any work, and ``restart``
removes only the study's run files, traces and record.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Callable
from functools import partial
from operator import attrgetter
from pathlib import Path
from typing import Any

import numpy as np

from ... import __version__, metrics
from ..._io import folder_lock
from ..._validation import check_choice
from ...sim.many import ENGINES
from ...sim.platform import compile_platform
from ..runs.ownership import check_own_folder, signature
from ..runs.publish import publish, restore_interrupted_swap
from ..runs.runfiles import RUN_FORMAT, check_fingerprint, digest, scan_runs
from ..runs.runner import Executor, run_pending
from . import conditions as cd
from . import controllers as ct
from . import runner
from .size import check_size
from .traces import TraceError, load_trace, trace_path

__all__ = ["METRICS", "RealismSettings", "aggregate", "run_study"]

STUDY_FORMAT = 1
RECORD = "realism-study.json"
# the study's subfolders and the names of the files it writes there
SUBFOLDERS = {"runs": r"run-\d{6,}\.json", "traces": r"run-\d{6,}\.npz"}
# the metrics summarised over a cell's runs (median, quartiles, min, max)
METRICS = (
    "rms_steady", "rms_startup", "rms_startup_qd", "peak_tau_startup", "peak_tau_steady",
    "chattering_steady", "chattering_startup", "saturated_any", "saturated_seconds",
    "settling", "l_hat_growth", "max_err_second_half",
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class RealismSettings:
    """Settings of a realism study.

    Parameters
    ----------
    horizon, dt : float
        Simulated time and plant step, s (every control period of the
        conditions must be a multiple of ``dt``).
    t_w : float
        End of the start-up window, s.
    seeds : int
        Replicates of each random condition (noise, model error, payload).
    seed : int
        The study's seed.
    is_quick : bool
        A short, coarse study: every output says so.
    conditions, entries : tuple of str, optional
        Keys to run (default every condition and every controller).
    fair_dir : str, optional
        Folder of ``fair_case1.json`` and ``fair_case2.json`` (default the shipped data).
    engine : {"simulate", "runs", "auto", "lanes"}, default "simulate"
        The loop of each task's runs (:func:`fosmc.sim.many.simulate_many`):
        "simulate" gives the shipped page's numbers to the bit; "lanes" (or
        "auto") runs a task's runs of one controller on the vectorised lane
        engine, faster, to rounding (a chattering run carries rounding far;
        ``docs/speed.md``). It is part of the fingerprint unless "simulate".
    """

    horizon: float = 20.0
    dt: float = 1e-4
    t_w: float = metrics.T_W
    seeds: int = 8
    seed: int = 0
    is_quick: bool = False
    conditions: tuple[str, ...] | None = None
    entries: tuple[str, ...] | None = None
    fair_dir: str | None = None
    engine: str = "simulate"

    @classmethod
    def quick(cls, **changes: Any) -> RealismSettings:
        """A study for CI: 4 s, dt 2e-4 s, 2 seeds, marked quick.

        Returns
        -------
        RealismSettings
            The quick settings, with ``changes`` applied.
        """
        return cls(**({"horizon": 4.0, "dt": 2e-4, "seeds": 2, "is_quick": True} | changes))

    def __post_init__(self) -> None:
        for k in ("horizon", "dt", "t_w"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:  # fmt: skip
                raise ValueError(f"{k} must be a finite number > 0, got {v!r}")
        if not self.t_w < self.horizon:
            raise ValueError(f"t_w must be below the horizon {self.horizon:g} s, got {self.t_w!r}")
        for k in ("seeds", "seed"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if k == "seeds" else 0):
                raise ValueError(f"{k} must be an integer >= {1 if k == 'seeds' else 0}, "
                                 f"got {v!r}")  # fmt: skip
        for c in self.conditions or ():
            cd.condition(c)
        check_choice("engine", self.engine, ENGINES)

    def selected_conditions(self) -> list[cd.Condition]:
        """The conditions of the study, in table order.

        Returns
        -------
        list of Condition
            The chosen conditions (all if none was chosen).
        """
        keys = self.conditions
        return [c for c in cd.CONDITIONS if keys is None or c.key in keys]

    def selected_entries(self) -> list[ct.Entry]:
        """The controllers of the study.

        Returns
        -------
        list of Entry
            The chosen controllers (all if none was chosen).
        """
        all_ = ct.entries(self.fair_dir)
        if self.entries is None:
            return all_
        unknown = set(self.entries) - {e.key for e in all_}
        if unknown:
            raise ValueError(f"unknown controller entries {sorted(unknown)}; valid are "
                             f"{', '.join(e.key for e in all_)}")  # fmt: skip
        return [e for e in all_ if e.key in self.entries]


def config(st: RealismSettings, conds: list[cd.Condition], ents: list[ct.Entry]) -> dict:
    """The resolved configuration whose digest is the study's fingerprint.

    Parameters
    ----------
    st : RealismSettings
        The settings.
    conds, ents : list
        The conditions and controllers.
    """
    fields = dataclasses.asdict(st) | {"conditions": None, "entries": None}
    if st.engine == "simulate":  # the fingerprint of a study from before the option
        del fields["engine"]
    d = {
        "study": "fosmc realism", "format": STUDY_FORMAT, "run_format": RUN_FORMAT, **fields,
        "condition_table": [dataclasses.asdict(c) for c in conds],
        "controllers": [dataclasses.asdict(e) for e in ents],
    }  # fmt: skip
    return json.loads(json.dumps(d, allow_nan=True))


def _stats(xs: list[float]) -> dict[str, float | None]:
    a = np.asarray([x for x in xs if x is not None and math.isfinite(x)], dtype=float)
    if a.size == 0:
        return {"median": None, "q1": None, "q3": None, "min": None, "max": None}
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(a.min()),
            "max": float(a.max())}  # fmt: skip


def aggregate(rows: list[dict], conds: list[cd.Condition], ents: list[ct.Entry]) -> dict:
    """One cell per condition × controller: status, divergence rate, spread of each metric.

    Parameters
    ----------
    rows : list of dict
        The runs' rows.
    conds, ents : list
        The conditions and controllers.

    Returns
    -------
    dict
        ``cells[condition][entry]`` = ``{"status", "n", "n_diverged",
        "divergence_rate", "first_divergence", "metrics": {name: stats}}``;
        status is "ok", "diverged" (every run), "partly diverged" or "missing".
    """
    by: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        by.setdefault((r["condition"], r["entry"]), []).append(r)
    cells: dict[str, dict[str, dict]] = {}
    for c in conds:
        cells[c.key] = {}
        for e in ents:
            rs = by.get((c.key, e.key), [])
            ok = [r for r in rs if r["status"] == "ok"]
            div = [r for r in rs if r["status"] == "diverged"]
            if not rs:
                status = "missing"
            elif not ok:
                status = "diverged"
            else:
                status = "partly diverged" if div else "ok"
            cell = {"status": status, "n": len(rs), "n_diverged": len(div),
                    "divergence_rate": len(div) / len(rs) if rs else None,
                    "first_divergence": min(div, key=lambda r: r["t_diverged"])["message"]
                    if div else None,
                    "metrics": {m: _stats([r.get(m) for r in ok]) for m in METRICS}}  # fmt: skip
            if ok and "l_hat_final" in ok[0]:
                cell["l_hat_final"] = np.median([r["l_hat_final"] for r in ok], axis=0).tolist()
            cell["payload"] = _stats([r.get("payload") for r in rs])
            cells[c.key][e.key] = cell
    return cells


def _discard_runs(out: Path) -> None:
    """Remove the study's run files, traces and record (``restart``), and nothing else."""
    for sub, pattern in SUBFOLDERS.items():
        for p in (out / sub).glob("*") if (out / sub).is_dir() else ():
            if re.fullmatch(pattern, p.name) or p.name.startswith(".run-"):
                p.unlink(missing_ok=True)
    (out / RECORD).unlink(missing_ok=True)


def _redo_bad_traces(out: Path, specs: list, fp: str, log: Callable[[str], None] | None) -> None:
    """Run again each finished traced run whose trace is missing, damaged or another run's.

    Its run file (valid, so the study's own) is removed, so that the runner
    runs it again and writes both anew; the trace itself is replaced then.
    """
    good, _ = scan_runs(out, specs, fp)
    for i, row in good.items():
        spec = specs[i]
        if not spec.trace or row.get("status") != "ok":
            continue  # a diverged run leaves no trace
        path = trace_path(out / "traces", spec)
        try:
            why = None if load_trace(path, spec, fp) is not None else f"trace {path}: missing"
        except TraceError as exc:
            why = str(exc)
        if why:
            (out / "runs" / f"run-{i:06d}.json").unlink(missing_ok=True)
            if log:
                log(f"{why}; run {i} is run again")


def run_study(
    out: str | Path,
    settings: RealismSettings | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    restart: bool = False,
    progress: Callable[[int, int], None] | None = None,
    log: Callable[[str], None] | None = None,
    batch_size: int = 4,
) -> dict:
    """Run (or resume) the study into ``out`` and write its report.

    Parameters
    ----------
    out : path
        The output folder (see the module text).
    settings : RealismSettings, optional
        Default the full study.
    scheduler, workers
        As for :func:`fosmc.experiments.runs.executors.map_tasks`.
    restart : bool
        Discard the runs of ``out`` and start over.
    progress : callable, optional
        ``progress(done, total)`` over the runs.
    log : callable, optional
        Receives one-line notes.
    batch_size : int, default 4
        Runs per task (one controller's; simulated together with a batch
        ``engine``). The numbers do not depend on it.

    Returns
    -------
    dict
        ``counts`` (total, done_before, executed, skipped), ``cells``, ``verdicts``,
        ``files``, ``out``.

    Raises
    ------
    ConfigChangedError
        If ``out`` holds the runs of another configuration (and not ``restart``).
    FolderBusyError
        If another command is writing into ``out``.
    """
    from .report import write_report

    st = RealismSettings() if settings is None else settings
    out = Path(out)
    restore_interrupted_swap(out)  # its run files too, which a rerun resumes from
    check_own_folder(out, "realism", record=RECORD, subfolders=SUBFOLDERS)
    conds, ents = st.selected_conditions(), st.selected_entries()
    check_size(conds, len(ents), st.seeds, out)  # before a plan of that size is built
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out, "fosmc realism"):
        check_own_folder(out, "realism", record=RECORD, subfolders=SUBFOLDERS)  # under the lock
        if restart:
            _discard_runs(out)
        (out / "runs").mkdir(exist_ok=True)
        cfg = config(st, conds, ents)
        fp = digest(cfg)
        has_runs = any((out / "runs").glob("run-*.json"))
        check_fingerprint(out, "realism-study", cfg, has_runs, "runs")
        specs = runner.plan(conds, ents, st.seeds, st.seed)
        (out / "traces").mkdir(parents=True, exist_ok=True)
        args = {"entries": {e.key: e for e in ents}, "horizon": st.horizon, "dt": st.dt,
                "t_w": st.t_w, "traces": out / "traces", "study": fp}  # fmt: skip
        many = partial(runner.run_many, **args, engine=st.engine)
        _redo_bad_traces(out, specs, fp, log)
        # a task is a batch of one controller's runs, simulated together (runner.run_many)
        done = run_pending(partial(runner.job, **args), specs, out, fp,
                           Executor(scheduler, workers, batch_size), keep=runner.KEEP,
                           progress=progress,
                           many=many,
                           group=attrgetter("entry"))  # fmt: skip
        counts = {"total": done.total, "done_before": done.done_before,
                  "executed": done.executed, "skipped": done.failed}  # fmt: skip
        if log and counts["done_before"]:
            log(f"resumed: {counts['done_before']} of {counts['total']} runs were already done")
        good, _ = scan_runs(out, specs, fp)
        rows = [good[i] for i in sorted(good)]
        counts["platforms"] = sorted({str(r.get("platform", "unknown")) for r in rows})
        cells = aggregate(rows, conds, ents)
        manifest = {
            **signature("realism"),
            "fosmc": __version__,
            "quick": st.is_quick,
            "fingerprint": fp,
            "platform": compile_platform(),
            "run_platforms": counts["platforms"],
        }
        result = publish(out, lambda stage: write_report(stage, st, conds, ents, cells, counts,
                                                         specs, fp),
                         manifest, carry=(RECORD, "runs", "traces"),
                         check=lambda: check_own_folder(out, "realism", record=RECORD,
                                                        subfolders=SUBFOLDERS))  # fmt: skip
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    result |= {"counts": counts, "cells": cells, "out": out, "files": files}
    return result
