"""The real-drive search: one NSGA-II study per controller, run by the study runner.

Every controller of :data:`~fosmc.experiments.drive.space.CONTROLLERS` gets the
same sampler (Optuna's NSGA-II, the same population, seed ``settings.seed + index``),
the same budget of trials, the same Monte Carlo seeds a trial (common random
numbers, :func:`~fosmc.experiments.drive.trial.seeds_of`), the same objectives
and the same start-up bound (:func:`startup_bound`). Its first trial is its
start gains with the realism study's estimator (enqueued).

Each study is one run of the study runner (:func:`fosmc.experiments.runs.runner.run_pending`):
it runs in this process, a process pool or a Dask cluster, and its records are
committed to ``out/runs/`` as soon as it ends, so that an interrupted search,
run again, repeats only the studies that had not ended. A study is sequential
(a generation is asked, simulated as one batch of the batch engine, and told
in the order asked), so its records depend on the settings only, not on
where it ran.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from ..._io import folder_lock
from ...sim.memory import format_bytes, memory_limit
from ..runs.executors import quiet_interrupted_trials
from ..runs.runfiles import check_fingerprint, clear_folder, digest, scan_runs
from ..runs.runner import Executor, run_pending
from . import space as sp
from .trial import DriveSettings, objectives, runs, seeds_of, simulate_trials

__all__ = ["StudySpec", "plan", "run_search", "run_study", "startup_bound"]

TRIAL_BYTES = 20_000  # a trial's record with its seeds' rows, in memory (rounded up)


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """One study: a controller's search (a run of the study runner).

    Attributes
    ----------
    index : int
        Its place in the plan (its run file).
    seed : int
        Its sampler's seed: the search's seed plus the controller's place in
        :data:`~fosmc.experiments.drive.space.CONTROLLERS` (so that a search of a
        few controllers gives each the study of the whole search).
    name : str
        The controller.
    bound : float
        The start-up chattering bound of every trial, N m/s.
    """

    index: int
    seed: int
    name: str
    bound: float


def startup_bound(st: DriveSettings) -> tuple[float, dict]:
    """The bound on every trial's worst-seed start-up chattering, N m/s, and its source trial.

    (1 + ``st.startup_slack``) times that of the proposed method's (AFoFxNTSM's)
    start trial on the same seeds: the rule of the ideal arm's search
    (``startup_chattering_rule="paper"``), on the real drive.

    Parameters
    ----------
    st : DriveSettings
        The search's settings.

    Returns
    -------
    (float, dict)
        The bound and the start trial's metrics.
    """
    name = sp.CONTROLLERS[0]
    m = simulate_trials(
        runs(name, sp.start_params(name), st, seeds_of(st.seed, st.seeds)), st.seeds, st.t_w
    )[0]
    if m["status"] != "ok":
        raise RuntimeError(
            f"the start trial of {name} does not finish on the real drive "
            f"({m['status']}), so it cannot set the start-up bound"
        )
    return (1.0 + st.startup_slack) * m["chattering_startup_worst"], m


def _suggest(trial: Any, name: str, kinds: tuple[str, ...]) -> dict[str, Any]:
    p: dict[str, Any] = {
        k: trial.suggest_float(k, b.lo, b.hi, log=b.log) for k, b in sp.space(name).items()
    }
    p["estimator"] = trial.suggest_categorical("estimator", list(kinds))
    return p


def run_study(
    spec: StudySpec,
    st: DriveSettings,
    *,
    threads: int = 1,
    progress: Callable[[int, int], None] | None = None,
    make_runs: Callable[[str, dict, list[int]], list] | None = None,
    estimators: tuple[str, ...] = sp.ESTIMATORS,
) -> list[dict]:
    """Run one controller's NSGA-II study; return every trial's record, in trial order.

    Parameters
    ----------
    spec : StudySpec
        The controller, its sampler's seed and the start-up bound.
    st : DriveSettings
        Budget, seeds and simulation settings.
    threads : int, default 1
        Threads of each generation's batch.
    progress : callable, optional
        Called as ``progress(done, total)`` after each generation.
    make_runs : callable, optional
        ``make_runs(name, params, seeds) -> list of Run``, one run per seed: the
        runs of a trial on another robot or drive (a tutorial's arm, say). Default:
        :func:`~fosmc.experiments.drive.trial.runs` on ``st``'s condition of the PUMA 560.
    estimators : tuple of str
        The estimators searched (default all of
        :data:`~fosmc.experiments.drive.space.ESTIMATORS`); the start trial's is the first.

    Returns
    -------
    list of dict
        ``{"trial", "params", "metrics"}``; the metrics are
        :func:`~fosmc.experiments.drive.trial.score`'s with ``startup_violation``
        (worst start-up chattering minus the bound, N m/s; <= 0 is feasible).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_interrupted_trials()
    sampler = optuna.samplers.NSGAIISampler(population_size=st.population, seed=spec.seed)
    study = optuna.create_study(directions=["minimize"] * 3, sampler=sampler)
    bad = [k for k in estimators if k not in sp.ESTIMATORS] or ([] if estimators else ["none"])
    if bad:
        raise ValueError(f"estimators must be some of {sp.ESTIMATORS}, got {estimators!r}")
    study.enqueue_trial(sp.start_params(spec.name) | {"estimator": estimators[0]})
    seeds = seeds_of(st.seed, st.seeds)
    if make_runs is None:
        make_runs = partial(runs, st=st)
    records: list[dict] = []
    while len(records) < st.trials:
        size = st.population + (1 if not records else 0)  # the enqueued trial is no generation's
        asked = [study.ask() for _ in range(min(size, st.trials - len(records)))]
        params = [_suggest(t, spec.name, estimators) for t in asked]
        batch = [r for p in params for r in make_runs(spec.name, p, seeds=seeds)]
        scored = simulate_trials(batch, st.seeds, st.t_w, threads)
        for t, p, m in zip(asked, params, scored, strict=True):  # told in the order asked
            v = m.get("chattering_startup_worst", math.inf) - spec.bound
            if m["status"] == "ok":
                m["startup_violation"] = v
            t.set_constraint("startup_chattering", v if math.isfinite(v) else 1e12)
            records.append({"trial": t.number, "params": p, "metrics": m})
            study.tell(t, objectives(m))
        if progress is not None:
            progress(len(records), st.trials)
    return records


def plan(
    st: DriveSettings, bound: float, names: tuple[str, ...] = sp.CONTROLLERS
) -> list[StudySpec]:
    """The studies of the search, one per controller, in a fixed order.

    Parameters
    ----------
    st : DriveSettings
        The settings (the base seed).
    bound : float
        The start-up chattering bound, N m/s.
    names : tuple of str
        The controllers.

    Returns
    -------
    list of StudySpec
    """
    for n in names:
        sp.space(n)  # an unknown controller lists the valid ones
    return [StudySpec(i, st.seed + sp.CONTROLLERS.index(n), n, bound) for i, n in enumerate(names)]


def _study_row(spec: StudySpec, st: DriveSettings, quiet: bool) -> dict:
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if done == total or done % max(1, total // 5) < st.population + 1:
            print(f"  {spec.name}: {done}/{total} trials", flush=True)

    recs = run_study(spec, st, progress=None if quiet else progress)
    return {
        "index": spec.index,
        "name": spec.name,
        "status": "ok",
        "records": recs,
        "seconds": time.perf_counter() - t0,
    }


def _check_memory(st: DriveSettings, n: int) -> None:
    need = n * st.trials * TRIAL_BYTES
    limit, source = memory_limit()
    if need > limit:
        raise ValueError(
            f"{n} studies of {st.trials} trials need about {format_bytes(need)}, "
            f"more than the {format_bytes(limit)} one process may take ({source})"
        )


def run_search(
    out: str | Path,
    st: DriveSettings,
    *,
    names: tuple[str, ...] = sp.CONTROLLERS,
    workers: int | None = 1,
    scheduler: str | None = None,
    quiet: bool = False,
    restart: bool = False,
) -> tuple[dict[str, list[dict]], dict]:
    """Run (or resume) every study in ``out``; return the records and the search's facts.

    Parameters
    ----------
    out : path
        The search's folder (created): ``drive-search.json`` holds the
        fingerprint of the settings, ``runs/`` a file per finished study.
    st : DriveSettings
        The settings.
    names : tuple of str
        The controllers searched.
    workers : int, optional
        Processes of the pool or of a Dask LocalCluster, each running whole studies.
    scheduler : None, "serial", "local" or "tcp://host:port"
        Where the studies run (:class:`~fosmc.experiments.runs.runner.Executor`).
    quiet : bool
        No progress lines.
    restart : bool
        Discard the studies already in ``out`` and start over.

    Returns
    -------
    (dict, dict)
        Controller -> its records; and ``bound``, ``bound_trial``, ``seconds``
        (per study) and ``wall_seconds``.
    """
    _check_memory(st, len(names))
    executor = Executor(scheduler, workers, batch_size=1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with folder_lock(out, "fosmc drive tune"):
        if restart:
            clear_folder(out)
            (out / "drive-search.json").unlink(missing_ok=True)
        bound, bound_trial = startup_bound(st)
        specs = plan(st, bound, names)
        config = {
            "settings": dataclasses.asdict(st),
            "names": list(names),
            "bound": bound,
            "spaces": {
                n: {k: dataclasses.asdict(b) for k, b in sp.space(n).items()} for n in names
            },
            "estimators": list(sp.ESTIMATORS),
        }
        has_runs = any((out / "runs").glob("run-*.json"))
        fp = digest(config)
        check_fingerprint(out, "drive-search", config, has_runs, "studies")
        run_pending(partial(_study_row, st=st, quiet=quiet), specs, out, fp, executor)
        good, _ = scan_runs(out, specs, fp)
    missing = [s.name for s in specs if s.index not in good]
    if missing:
        raise RuntimeError(
            f"the studies of {', '.join(missing)} did not finish; run again to resume them"
        )
    rows = {s.name: good[s.index] for s in specs}
    facts = {
        "bound": bound,
        "bound_trial": {k: v for k, v in bound_trial.items() if k != "seeds"},
        "seconds": {n: round(r["seconds"], 1) for n, r in rows.items()},
        "wall_seconds": round(time.perf_counter() - t0, 1),
    }
    return {n: r["records"] for n, r in rows.items()}, facts
