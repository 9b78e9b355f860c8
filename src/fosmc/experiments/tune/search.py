"""Gain tuning with Optuna: a weighted objective, resumable SQLite storage, trials in rounds.

The search space is the sweep file's ``[axes]``: a random axis
``{ low, high, log }`` is a float parameter, a grid axis a categorical one.
Each trial simulates the configured case on the *nominal* plant (no
parameter perturbation, no initial offset; the Monte Carlo belongs to
``fosmc sweep``, so a tune file has no ``[sweep]`` section and no
``robot.perturbation``, ``scenario.disturbance_scale``,
``scenario.uncertainty_scale`` or ``scenario.initial_error``) and scores

    J = w_rms · mean_i RMS_i + w_chattering · mean_i chattering_i + w_effort · effort

with the weights of ``[tune] weights`` (default rms = 1, others 0; each
finite and >= 0, at least one > 0). A robot with other than 3 joints tracks
a joint sinusoid, as in a sweep. The base gains (``.paper()`` with
``[controller] gains``) are scored first, so the report can say whether the
search improved on them (and a configuration that cannot run fails before
the study starts).

``[tune]`` keys: ``trials`` (default 30), ``weights``, ``study`` (name, default
"fosmc"), ``seed`` (default 0). The study lives in ``out/tune.db``: running
the same command again continues it up to ``trials`` completed trials, never
more. ``out/tune.json`` holds the fingerprint of the resolved configuration
(all but ``trials``): a different one is refused unless ``restart``. A lock
keeps a second tune out of the folder. This process holds the study and its
sampler; each round it asks ``batch`` trials, has them scored by the study
runner's executor (this process, a process pool, or Dask: workers ignore
Ctrl-C and die with their parent) and tells them in the order asked, so the
trials depend on the seed and ``batch`` only. A trial cut short is marked
failed and does not count.
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ... import control, metrics
from ..._extras import require
from ..._io import atomic_savefig, atomic_write_text, folder_lock
from ...sim import Bounds, SimulationDiverged
from ...simulation import simulate
from ..runs.executors import cleanup_shielded, quiet_interrupted_trials
from ..runs.ownership import check_study_folder
from ..runs.runfiles import check_fingerprint, config_dict
from ..runs.runner import Executor
from ..sweep.checks import ConfigError, read_toml
from ..sweep.config import Sweep
from ..sweep.plan import nominal_setup
from .config import read_config

__all__ = ["objective_value", "tune"]

PENALTY = 1e9  # the objective stored for a trial whose run diverged or whose gains are invalid
OUTPUTS = ("best_gains.toml", "trials.csv", "history.png")


def objective_value(sw: Sweep, gains: dict, weights: dict) -> float:
    """J for ``gains`` on the nominal plant (inf if the run diverges or the gains are invalid).

    Parameters
    ----------
    sw : Sweep
        The tuning's configuration: controller, plant, case and simulation settings.
    gains : dict
        Gains changed from the controller's ``.paper()`` ones.
    weights : dict
        ``"rms"``, ``"chattering"`` and ``"effort"`` -> weight of that metric in J.

    Returns
    -------
    float
        The weighted objective J, or ``inf``.
    """
    try:
        ctrl = control.get(sw.controller).paper().replace(**gains)
    except ValueError:
        return math.inf
    run = nominal_setup(sw)
    try:
        res = simulate(run.plant, ctrl, run.scenario, dt=sw.dt, control_dt=sw.control_dt,
                       nominal=run.nominal, bounds=Bounds(q=sw.q_bound))  # fmt: skip
    except SimulationDiverged:
        return math.inf
    j = weights["rms"] * float(np.mean(metrics.rms(res)))
    j += weights["chattering"] * float(np.mean(metrics.chattering(res)))
    j += weights["effort"] * metrics.control_effort(res)
    return j


def _suggest(trial, sw: Sweep) -> dict:
    gains = dict(sw.gains)
    for k, (lo, hi, log) in sw.random.items():
        gains[k] = trial.suggest_float(k, lo, hi, log=log)
    for k, vals in sw.grid.items():
        gains[k] = trial.suggest_categorical(k, list(vals))
    return gains


def _storage(url: str):
    import optuna

    return optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 60}})


@contextlib.contextmanager
def _database_errors(db: Path):
    """Name the tune database in an error of its storage (SQLAlchemy's names only its SQL)."""
    from sqlalchemy.exc import SQLAlchemyError

    try:
        yield
    except SQLAlchemyError as exc:
        reason = getattr(exc, "orig", None) or exc
        raise OSError(f"tune database {str(db)!r}: {reason}; if it is damaged or not fosmc "
                      "tune's, remove it or run again with --restart (its trials are then "
                      "lost)") from exc  # fmt: skip


def _score(number: int, sw: Sweep, gains: dict, weights: dict) -> tuple[int, float]:
    """One trial's objective (in a worker): ``(trial number, J)``."""
    return number, objective_value(sw, gains, weights)


def _search(study, sampler_seed: int, sw: Sweep, weights: dict, remaining: int, batch: int,
            executor: Executor, tick: Callable[[int], None]) -> None:  # fmt: skip
    """Ask ``batch`` trials at a time, score them through ``executor``, tell them in order.

    The trials of a round are asked before any of them is scored, so that the
    search depends on ``batch`` (and the seed), never on who scores them: the
    same seed and batch give the same trials with one worker, a pool or Dask.
    A trial that raises is left RUNNING (the caller marks it failed).
    """
    import optuna

    study.sampler = optuna.samplers.TPESampler(seed=sampler_seed)
    done, values = 0, {}
    while done < remaining:
        trials = [study.ask() for _ in range(min(batch, remaining - done))]
        tasks = [(t.number, sw, _suggest(t, sw), weights) for t in trials]
        executor.map(_score, tasks, lambda r: values.__setitem__(*r))
        for t in trials:  # in the order asked
            v = values[t.number]
            study.tell(t, v if math.isfinite(v) else PENALTY)
            done += 1
            tick(done)


def _fail_running(study) -> None:
    """Mark the study's RUNNING trials failed (under the folder's lock, they are stale)."""
    import optuna

    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        with contextlib.suppress(Exception):
            study.tell(t.number, state=optuna.trial.TrialState.FAIL)


def tune(
    config: str | Path,
    out: str | Path,
    *,
    trials: int | None = None,
    batch: int = 1,
    executor: Executor | None = None,
    restart: bool = False,
    progress: Callable[[int, int], None] | None = None,
    log: Callable[[str], None] | None = None,
) -> str:
    """Run (or continue) the study; write ``best_gains.toml``, ``trials.csv``, ``history.png``.

    Parameters
    ----------
    config : path
        The TOML file (a sweep file with a ``[tune]`` section and ``[axes]``).
    out : path
        Output folder; holds ``tune.db``, the study's storage, and ``tune.json``.
    trials : int, optional
        Total completed trials to reach, >= 1 (overrides ``[tune] trials``).
    batch : int
        Trials asked of the sampler per round, >= 1; the trials depend on it
        (and on the seed), not on the executor. Default 1: each trial is
        asked after the one before it has been told, the sequential search;
        more workers than ``batch`` have nothing to do.
    executor : Executor, optional
        Who scores the trials of a round (:class:`~fosmc.experiments.runs.Executor`:
        a pool, or Dask); default this process.
    restart : bool
        Discard the folder's study and outputs and start over.
    progress : callable, optional
        ``progress(done, total)`` at the start and after each trial.
    log : callable, optional
        Receives one-line notes (how many trials a resumed study had done).

    Returns
    -------
    str
        A short report: base objective, best objective, whether it improved, best gains.

    Raises
    ------
    ConfigError
        If the file is invalid (named key), or its base gains cannot run.
    ConfigChangedError
        If ``out`` holds a study of another configuration (and not ``restart``).
    FolderBusyError
        If another tune is running into ``out``.
    MissingExtraError
        Without Optuna (the ``tune`` extra).
    RuntimeError
        If a worker fails, or no trial gave a finite objective (then
        ``best_gains.toml`` is not written).
    """
    if trials is not None and (not isinstance(trials, int) or isinstance(trials, bool)
                               or trials < 1):  # fmt: skip
        raise ValueError(f"trials must be an integer >= 1, got {trials!r}")
    if not isinstance(batch, int) or isinstance(batch, bool) or batch < 1:
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    executor = Executor("serial") if executor is None else executor
    if not isinstance(executor, Executor):
        raise TypeError(f"executor must be a fosmc.experiments.runs.Executor, got {executor!r}")
    optuna = require("optuna", "tune", "fosmc tune")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    quiet_interrupted_trials()
    config = Path(config)
    src = str(config)
    sw, opts = read_config(read_toml(config), src)
    if not (sw.random or sw.grid):
        raise ConfigError(src, "axes", "tuning needs at least one axis to search")
    total = trials or opts["trials"]
    out = Path(out)
    check_study_folder(out, "tune", restart=restart)  # before the folder or its lock is made
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out, "fosmc tune"):
        db = out / "tune.db"
        if restart:
            for name in ("tune.db", "tune.json", *OUTPUTS):
                (out / name).unlink(missing_ok=True)
        fingerprint_data = {"sweep": config_dict(sw),
                            "tune": {k: opts[k] for k in ("weights", "study", "seed")}}  # fmt: skip
        check_fingerprint(out, "tune", fingerprint_data, db.exists(), "trials")
        base = objective_value(sw, dict(sw.gains), opts["weights"])  # a bad config fails here
        with _database_errors(db):
            url = f"sqlite:///{db.resolve()}"
            study = optuna.create_study(study_name=opts["study"], storage=_storage(url),
                                        direction="minimize", load_if_exists=True)  # fmt: skip
            _fail_running(study)
            complete = optuna.trial.TrialState.COMPLETE
            n0 = len(study.get_trials(deepcopy=False, states=(complete,)))
            finished = [t for t in study.get_trials(deepcopy=False) if t.state.is_finished()]
            remaining = max(total - n0, 0)
            if n0 and log is not None:
                log(f"resuming: {n0} of {total} trials already done in {db}")
            if progress:
                progress(min(n0, total), total)

            def tick(k: int) -> None:
                if progress:
                    progress(n0 + k, total)

            try:
                if remaining:  # a resumed search draws from a new seed (as many trials as finished)
                    _search(study, opts["seed"] + 1000 * len(finished), sw, opts["weights"],
                            remaining, batch, executor, tick)  # fmt: skip
            finally:
                with cleanup_shielded():
                    _fail_running(study)
            done = study.get_trials(deepcopy=False, states=(complete,))
        scored = [t for t in done if t.value < PENALTY]
        best = min(scored, key=_value) if scored else None
        best_gains = dict(sw.gains) | (best.params if best is not None else {})
        _write_outputs(out, sw, done, best_gains, base, write_gains=best is not None)
        if best is None:
            raise RuntimeError(
                f"none of the {len(done)} trials gave a finite objective (every run diverged or "
                f"its gains were invalid), so {out / 'best_gains.toml'} is not written; "
                f"{out / 'trials.csv'} lists them: widen or move the [axes]"
            )
    improved = best.value < base
    lines = [
        f"{len(done)} trials in {out / 'tune.db'} (study {opts['study']!r})",
        f"objective of the base gains : {base:.6g}",
        f"best objective              : {best.value:.6g} (trial {best.number})",
        "the search improved on the base gains" if improved
        else "the search did NOT improve on the base gains",
        f"best gains: {', '.join(f'{k} = {v:.6g}' for k, v in best.params.items())}",
        f"wrote {out / 'best_gains.toml'}, {out / 'trials.csv'}, {out / 'history.png'}",
    ]  # fmt: skip
    return "\n".join(lines)


def _value(t) -> tuple[float, int]:
    return (t.value, t.number)


def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def _write_outputs(out: Path, sw: Sweep, done, best_gains: dict, base: float,
                   write_gains: bool = True) -> None:  # fmt: skip
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if write_gains:
        toml = [f"# best gains of `fosmc tune`; use with `fosmc simulate --gains {out.name}/"
                "best_gains.toml`", "[controller]", f"name = {_toml_value(sw.controller)}",
                "", "[controller.gains]"]  # fmt: skip
        toml += [f"{k} = {_toml_value(v)}" for k, v in best_gains.items()]
        atomic_write_text(out / "best_gains.toml", "\n".join(toml) + "\n")
    else:
        (out / "best_gains.toml").unlink(missing_ok=True)
    keys = sorted({k for t in done for k in t.params})
    rows = ["trial,objective," + ",".join(keys)]
    rows += [f"{t.number},{t.value!r}," + ",".join(repr(t.params.get(k, "")) for k in keys)
             for t in sorted(done, key=lambda t: t.number)]  # fmt: skip
    atomic_write_text(out / "trials.csv", "\n".join(rows) + "\n")
    vals = np.array([t.value for t in sorted(done, key=lambda t: t.number)])
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(np.arange(vals.size), vals, "o", ms=3, alpha=0.6, label="trial")
    ax.plot(np.arange(vals.size), np.minimum.accumulate(vals), "-", label="best so far")
    if math.isfinite(base):
        ax.axhline(base, color="k", ls="--", label="base gains (.paper())")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective J")
    ax.set_title(f"fosmc tune: {sw.controller}")
    ax.legend()
    atomic_savefig(fig, out / "history.png", dpi=110)
    plt.close(fig)
