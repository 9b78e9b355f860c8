"""Fair tuning: every compared controller searched with the same sampler, budget and objectives.

A comparison of two controllers is only as fair as the tuning of each. Here
every controller of a case gets

- the same three objectives, all minimised (:data:`fosmc.metrics.OBJECTIVES`):
  the steady RMS error (mean over joints, window [T_w, T]), the peak torque
  after start-up (max over joints, [T_w, T]) and the steady chattering index
  (mean over joints, [T_w, T]);
- the same sampler (Optuna's NSGA-II, the same population and seed rule),
  the same number of trials, and a search box of comparable breadth (two to
  three decades on every gain, log-uniform, around its published or shipped
  value, which is enqueued as the first trial);
- the same plant (the AKB PUMA 560), the same case of the paper, horizon,
  step and control period.

The result is a Pareto front per controller and per case. The search is run
for ``2 N`` trials and the front of the first ``N`` is kept beside it, so
that convergence can be shown: :func:`front_shift` measures how far the
doubled budget moved the front.

``fosmc tune --fair`` runs it and writes one JSON file per case with the
fronts, the chosen gains and their provenance (command, seed, budget, date);
the shipped files in ``fosmc/experiments/data/`` are read by
``fosmc reproduce``, which does not search again.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__, control, metrics, robots, scenarios
from ..sim import SimulationDiverged, simulate
from ._io import atomic_write_text
from ._paper import PAPER_RMS

__all__ = [
    "CASES",
    "PROPOSED",
    "SPACES",
    "FairSettings",
    "Param",
    "build_controller",
    "evaluate",
    "front_shift",
    "hypervolume",
    "load_fair",
    "pareto_mask",
    "run_study",
    "tune_fair",
]

# The controllers compared in each case: the paper's method first, then the others.
CASES: dict[int, tuple[str, ...]] = {
    1: ("FoFxNTSM", "ATDENTSM"),
    2: ("AFoFxNTSM", "FoFxNTSM", "ATDENTSM"),
}
PROPOSED = {1: "FoFxNTSM", 2: "AFoFxNTSM"}
PENALTY = (1e3, 1e9, 1e9)  # objectives of a run that diverged (dominated by every real run)
# The start-up torque is no objective (its one-sample impulse at t = 0 is an artifact of the
# singular RL term), but it is bounded: no gains may use more start-up torque than the
# proposed method's paper gains do, plus this slack.
STARTUP_SLACK = 0.1


@dataclasses.dataclass(frozen=True)
class Param:
    """One searched gain: the interval [lo, hi], log-uniform if ``log``."""

    lo: float
    hi: float
    log: bool = True


_SURFACE = {
    "delta1": Param(0.5, 50.0),
    "delta2": Param(0.5, 50.0),
    "delta3": Param(0.5, 50.0),
    "beta1": Param(0.5, 0.95, False),
    "beta2": Param(1.1, 2.5, False),
    "alpha": Param(0.5, 0.99, False),
    "delta4": Param(1.0, 500.0),
    "delta5": Param(1.0, 500.0),
    "delta6": Param(1e-3, 10.0),
    "zeta1": Param(0.3, 0.95, False),
    "zeta2": Param(1.05, 2.5, False),
    "alpha1": Param(0.0, 0.9, False),
}
# ``gamma`` is γ1 = γ2 = γ3 of eq. (34), as in the paper; ``m1..m3`` scale M̄ of ATDENTSM
# relative to the diagonal of M(q(0)) of the AKB PUMA.
SPACES: dict[str, dict[str, Param]] = {
    "AFoFxNTSM": {**_SURFACE, "gamma": Param(1e-4, 10.0), "omega": Param(1e-3, 1.0)},
    "FoFxNTSM": {
        **_SURFACE,
        "iota1": Param(1e-4, 10.0),
        "iota2": Param(1e-4, 10.0),
        "iota3": Param(1e-4, 10.0),
    },
    "ATDENTSM": {
        "beta": Param(1.0, 1e3),
        "rho": Param(1.05, 1.95, False),
        "gamma": Param(1.0, 1e6),
        "epsilon": Param(1e-5, 1e-1),
        "phi": Param(1e-4, 1.0),
        "m1": Param(0.1, 2.0),
        "m2": Param(0.1, 2.0),
        "m3": Param(0.1, 2.0),
    },
}


@dataclasses.dataclass(frozen=True)
class FairSettings:
    """Settings of the fair search.

    Parameters
    ----------
    horizon, dt, control_dt : float
        Simulated time, plant step and control period, s (those of ``fosmc reproduce``).
    t_w : float
        End of the start-up window, s; the objectives are taken over [t_w, horizon].
    trials : int
        N, the budget of each controller; the search runs 2 N trials and keeps the
        front of the first N to show convergence.
    population : int
        NSGA-II population size.
    seed : int
        Base seed; each (case, controller) study gets ``seed + 100 case + index``.
    tolerance : float
        Relative move of the front's hypervolume (log space) accepted as converged.
    startup_cap : float, optional
        Bound on the start-up peak torque (window [0, t_w)), N m, for every trial
        (a constraint of NSGA-II). Default: (1 + :data:`STARTUP_SLACK`) times the
        start-up peak of the proposed method's ``.paper()`` gains in that case.
    """

    horizon: float = 20.0
    dt: float = 1e-4
    control_dt: float = 1e-3
    t_w: float = metrics.T_W
    trials: int = 400
    population: int = 40
    seed: int = 0
    tolerance: float = 0.05
    startup_cap: float | None = None

    def __post_init__(self) -> None:
        for k in ("horizon", "dt", "control_dt", "t_w", "tolerance"):
            v = getattr(self, k)
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not math.isfinite(v)
                or v <= 0
            ):
                raise ValueError(f"{k} must be a finite number > 0, got {v!r}")
        for k in ("trials", "population"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 2:
                raise ValueError(f"{k} must be an integer >= 2, got {v!r}")
        cap = self.startup_cap
        if cap is not None and (isinstance(cap, bool) or not cap > 0 or not math.isfinite(cap)):
            raise ValueError(f"startup_cap must be a finite number > 0, got {cap!r}")
        if not self.t_w < self.horizon:
            raise ValueError(f"t_w must be below the horizon {self.horizon:g}, got {self.t_w!r}")


# The starting point of the ATDENTSM search: the gains of the earlier RMS-only random
# search (tools/tune_atdentsm.py of 2026-12-13, since removed), frozen here so that the
# fair search does not depend on what ATDENTSM.paper() returns later.
ATDENTSM_START: dict[str, Any] = {
    "beta": 100.2,
    "rho": 1.458,
    "gamma": 1.617e5,
    "epsilon": 4.68e-3,
    "phi": 0.0595,
    "mbar": (3.365, 8.068, 0.6986),
}


def start_controller(name: str) -> control.Controller:
    """The gains each study starts from: ``.paper()``, or :data:`ATDENTSM_START` for ATDENTSM.

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.
    """
    if name == "ATDENTSM":
        return control.ATDENTSM(**ATDENTSM_START)
    return control.get(name).paper()


def _diag_m0() -> np.ndarray:
    sc = scenarios.paper_case(2, 1.0)
    return np.diag(robots.Puma560().mass_matrix(sc.q0))


def build_controller(name: str, params: dict[str, float]) -> control.Controller:
    """The controller ``name`` at its start gains with the searched ``params`` applied.

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.
    params : dict
        Values of the searched gains (the keys of ``SPACES[name]``, or a subset).

    Returns
    -------
    Controller
        Validated; ``gamma`` of AFoFxNTSM sets γ1 = γ2 = γ3, ``m1..m3`` of
        ATDENTSM set M̄ = m ⊙ diag M(q(0)).
    """
    if name not in SPACES:
        raise ValueError(f"no search space for {name!r}; valid are {', '.join(SPACES)}")
    unknown = set(params) - set(SPACES[name])
    if unknown:
        raise ValueError(f"unknown gains for {name}: {', '.join(sorted(unknown))}")
    g = {k: float(v) for k, v in params.items()}
    if name == "AFoFxNTSM" and "gamma" in g:
        gam = g.pop("gamma")
        g |= {"gamma1": gam, "gamma2": gam, "gamma3": gam}
    if name == "ATDENTSM" and any(k in g for k in ("m1", "m2", "m3")):
        base = start_controller(name)
        d = _diag_m0()
        m = [g.pop(f"m{j + 1}", base.mbar[j] / d[j]) for j in range(3)]
        g["mbar"] = tuple(float(v * d[j]) for j, v in enumerate(m))
    return start_controller(name).replace(**g)


def paper_params(name: str) -> dict[str, float]:
    """The searched gains of :func:`start_controller` (the first, enqueued trial of a study).

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.
    """
    c = start_controller(name)
    out = {}
    for k in SPACES[name]:
        if k == "gamma" and name == "AFoFxNTSM":
            out[k] = c.gamma1
        elif k in ("m1", "m2", "m3"):
            j = int(k[1]) - 1
            out[k] = float(c.mbar[j] / _diag_m0()[j])
        else:
            out[k] = float(getattr(c, k))
    # Clip into the box (FoFxNTSM's ι = 0 lies below its log range).
    return {k: min(max(v, SPACES[name][k].lo), SPACES[name][k].hi) for k, v in out.items()}


def evaluate(
    ctrl: control.Controller,
    case: int,
    *,
    horizon: float = 20.0,
    dt: float = 1e-4,
    control_dt: float = 1e-3,
    t_w: float = metrics.T_W,
    scenario: scenarios.Scenario | None = None,
) -> dict[str, Any]:
    """Simulate ``ctrl`` on Case ``case`` and return :func:`fosmc.metrics.summary` and a status.

    Parameters
    ----------
    ctrl : Controller
        Gains and law.
    case : {1, 2}
        The paper's case.
    horizon, dt, control_dt : float
        Simulated time, plant step and control period, s.
    t_w : float
        End of the start-up window, s.
    scenario : Scenario, optional
        Replaces ``paper_case(case, horizon)`` (a reading with another q(0), say).

    Returns
    -------
    dict
        ``status`` ("ok" or "diverged"), the summary metrics (NaN if diverged),
        and, for adaptive controllers, ``l_hat_final``.
    """
    sc = scenarios.paper_case(case, horizon) if scenario is None else scenario
    try:
        res = simulate(robots.Puma560(), ctrl, sc, dt=dt, control_dt=control_dt)
    except SimulationDiverged as exc:
        return {"status": "diverged", "reason": str(exc)}
    out: dict[str, Any] = {"status": "ok", **metrics.summary(res, t_w)}
    out["l_hat_final"] = [float(v) for v in res.adaptive[-1]]
    return out


def _objectives(m: dict) -> tuple[float, float, float]:
    if m.get("status") != "ok":
        return PENALTY
    return tuple(float(m[k]) for k in metrics.OBJECTIVES)  # type: ignore[return-value]


def run_study(
    name: str,
    case: int,
    settings: FairSettings,
    *,
    n_trials: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Run one NSGA-II study of ``name`` on Case ``case``; return every trial's record.

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.
    case : {1, 2}
        The paper's case.
    settings : FairSettings
        Budget, seed and simulation settings.
    n_trials : int, optional
        Number of trials; default ``2 * settings.trials``.
    progress : callable, optional
        Called as ``progress(done, total)`` after each trial.

    Returns
    -------
    list of dict
        ``{"trial", "params", "metrics"}`` in trial order. The first trial is
        ``.paper()`` (clipped into the box).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    total = 2 * settings.trials if n_trials is None else int(n_trials)
    seed = settings.seed + 100 * case + list(SPACES).index(name)
    sampler = optuna.samplers.NSGAIISampler(population_size=settings.population, seed=seed)
    study = optuna.create_study(directions=["minimize"] * 3, sampler=sampler)
    study.enqueue_trial(paper_params(name))
    space = SPACES[name]
    records: list[dict] = []
    sim = {"horizon": settings.horizon, "dt": settings.dt, "control_dt": settings.control_dt,
           "t_w": settings.t_w}  # fmt: skip
    cap = startup_cap(case, settings)

    def objective(trial):
        params = {k: trial.suggest_float(k, p.lo, p.hi, log=p.log) for k, p in space.items()}
        m = evaluate(build_controller(name, params), case, **sim)
        m["startup_cap"] = cap
        records.append({"trial": trial.number, "params": params, "metrics": m})
        excess = m["peak_tau_startup"] - cap if m["status"] == "ok" else 1e9
        trial.set_constraint("startup_peak", excess)
        if progress is not None:
            progress(len(records), total)
        return _objectives(m)

    study.optimize(objective, n_trials=total)
    return records


def startup_cap(case: int, settings: FairSettings) -> float:
    """The bound on the start-up peak torque of every trial of Case ``case``, N m.

    Parameters
    ----------
    case : {1, 2}
        The paper's case.
    settings : FairSettings
        Its ``startup_cap``, if set, is returned; otherwise (1 + :data:`STARTUP_SLACK`)
        times the start-up peak of ``PROPOSED[case]``'s paper gains.
    """
    if settings.startup_cap is not None:
        return float(settings.startup_cap)
    m = evaluate(control.get(PROPOSED[case]).paper(), case, horizon=settings.horizon,
                 dt=settings.dt, control_dt=settings.control_dt, t_w=settings.t_w)  # fmt: skip
    if m["status"] != "ok":
        raise RuntimeError(f"the paper gains of {PROPOSED[case]} diverge on Case {case}")
    return (1.0 + STARTUP_SLACK) * m["peak_tau_startup"]


def feasible(rec: dict) -> bool:
    """True if the run finished and kept within its start-up cap (if it has one).

    Parameters
    ----------
    rec : dict
        A trial record.
    """
    m = rec["metrics"]
    cap = m.get("startup_cap", math.inf)
    return m.get("status") == "ok" and m.get("peak_tau_startup", 0.0) <= cap


# --- fronts --------------------------------------------------------------------------------
def pareto_mask(points: np.ndarray) -> np.ndarray:
    """Boolean mask of the non-dominated rows of ``points`` (m, k), all objectives minimised.

    A row is dominated if another is <= in every objective and < in one.
    Duplicated rows are all kept.

    Parameters
    ----------
    points : ndarray, shape (m, k)
        Objective values.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f"points must have shape (m, k), got {p.shape}")
    keep = np.ones(p.shape[0], dtype=bool)
    for i in range(p.shape[0]):
        le = np.all(p <= p[i], axis=1)
        lt = np.any(p < p[i], axis=1)
        if np.any(le & lt):
            keep[i] = False
    return keep


def hypervolume(points: np.ndarray, ref: np.ndarray) -> float:
    """Volume dominated by ``points`` (m, k ≤ 3) and bounded by ``ref``, objectives minimised.

    Exact, by slicing along the first objective (O(m² log m) for k = 3).

    Parameters
    ----------
    points : ndarray, shape (m, k)
        Objective values; rows not below ``ref`` in every objective are ignored.
    ref : ndarray, shape (k,)
        Reference point.
    """
    p = np.asarray(points, dtype=float)
    r = np.asarray(ref, dtype=float)
    if p.ndim != 2 or p.shape[1] != r.size or r.size not in (1, 2, 3):
        raise ValueError(f"points (m, k) with k in 1..3 and ref (k,), got {p.shape}, {r.shape}")
    p = p[np.all(p < r, axis=1)]
    if p.shape[0] == 0:
        return 0.0
    if r.size == 1:
        return float(r[0] - p[:, 0].min())
    if r.size == 2:
        p = p[np.argsort(p[:, 0])]
        vol, best = 0.0, r[1]
        for i in range(p.shape[0]):
            x_next = p[i + 1, 0] if i + 1 < p.shape[0] else r[0]
            best = min(best, p[i, 1])
            vol += (x_next - p[i, 0]) * (r[1] - best)
        return float(vol)
    p = p[np.argsort(p[:, 0])]
    vol = 0.0
    for i in range(p.shape[0]):
        x_next = p[i + 1, 0] if i + 1 < p.shape[0] else r[0]
        if x_next > p[i, 0]:
            vol += (x_next - p[i, 0]) * hypervolume(p[: i + 1, 1:], r[1:])
    return float(vol)


def _log_objectives(records: list[dict]) -> np.ndarray:
    return np.log10(np.array([_objectives(r["metrics"]) for r in records]))


def front_shift(early: list[dict], late: list[dict]) -> dict[str, float]:
    """How far a doubled budget moved the front, in decades of the objectives.

    Parameters
    ----------
    early, late : list of dict
        Trial records after N and after 2 N trials (``late`` contains ``early``).

    Returns
    -------
    dict
        ``hv_early`` and ``hv_late``, hypervolumes of the two fronts in log10
        objective space (decades³) against a reference point one decade beyond
        the worst finite objective of ``late``; ``relative`` = (late - early)/late;
        ``epsilon``, the additive ε-indicator in decades: the smallest ε such
        that every point of the late front is dominated by an early point
        moved by ε (0 if the early front is as good everywhere).
    """
    a = _log_objectives([r for r in early if feasible(r)])
    b = _log_objectives([r for r in late if feasible(r)])
    if a.size == 0 or b.size == 0:
        return {"hv_early": 0.0, "hv_late": 0.0, "relative": math.inf, "epsilon": math.inf}
    ref = b.max(axis=0) + 1.0
    fa, fb = a[pareto_mask(a)], b[pareto_mask(b)]
    hva, hvb = hypervolume(fa, ref), hypervolume(fb, ref)
    eps = max(float(np.min(np.max(fa - y, axis=1))) for y in fb)
    return {
        "hv_early": hva,
        "hv_late": hvb,
        "relative": (hvb - hva) / hvb if hvb > 0 else 0.0,
        "epsilon": max(eps, 0.0),
    }


def front(records: list[dict]) -> list[dict]:
    """The non-dominated feasible records (finished, within the start-up cap), in trial order.

    Parameters
    ----------
    records : list of dict
        Trial records of :func:`run_study`.
    """
    ok = [r for r in records if feasible(r)]
    if not ok:
        return []
    mask = pareto_mask(np.array([_objectives(r["metrics"]) for r in ok]))
    return [r for r, keep in zip(ok, mask, strict=True) if keep]


def within_budget(records: list[dict], peak: float, chat: float, tol: float) -> dict | None:
    """The record of least steady RMS whose steady peak and chattering are within budget.

    Parameters
    ----------
    records : list of dict
        Trial records.
    peak, chat : float
        The budget: steady peak torque (N m) and steady chattering (N m/s).
    tol : float
        Relative slack on the budget, e.g. 0.1 for 10 %.
    """
    ok = [
        r
        for r in records
        if feasible(r)
        and r["metrics"]["peak_tau_steady"] <= peak * (1 + tol)
        and r["metrics"]["chattering_steady"] <= chat * (1 + tol)
    ]
    return min(ok, key=lambda r: r["metrics"]["rms_steady"]) if ok else None


def nearest_to(records: list[dict], rms_target: tuple[float, ...]) -> list[dict]:
    """Records sorted by the largest per-joint |log(RMS / target)| of the whole-run RMS.

    Parameters
    ----------
    records : list of dict
        Trial records.
    rms_target : tuple of float
        Per-joint RMS to approach, rad.
    """
    ok = [r for r in records if r["metrics"].get("status") == "ok"]

    def dist(r):
        return max(
            abs(math.log(r["metrics"][f"rms{j + 1}_whole"] / t)) for j, t in enumerate(rms_target)
        )

    return sorted(ok, key=dist)


# --- the whole job ----------------------------------------------------------------------------
def _worker_init(parent: int) -> None:
    """Pool initializer: leave Ctrl-C to the parent, and exit when the parent is gone.

    A SIGKILL of the parent then leaves no worker behind (each polls its parent id
    twice a second; ``parent`` is passed in, since a worker that starts after its
    parent died would otherwise take its new parent for it), and a SIGINT to the
    process group reaches only the parent, which terminates the pool.

    Parameters
    ----------
    parent : int
        The pid of the process that made the pool.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _study_job(args: tuple) -> tuple[str, int, list[dict], float]:
    name, case, settings, quiet = args
    t0 = time.perf_counter()
    step = max(1, settings.trials // 4)

    def progress(done, total):
        if done % step == 0 or done == total:
            print(f"  case {case} {name}: {done}/{total} trials", flush=True)

    recs = run_study(name, case, settings, progress=None if quiet else progress)
    return name, case, recs, time.perf_counter() - t0


def _slim(r: dict) -> dict:
    """A trial record without the divergence message (every metric in every window is kept)."""
    m = {k: v for k, v in r["metrics"].items() if k != "reason"}
    return {"trial": r["trial"], "params": r["params"], "metrics": m}


def summarize_case(
    case: int, studies: dict[str, list[dict]], settings: FairSettings, budget_tol: float = 0.1
) -> dict:
    """The data of one case: fronts after N and 2 N trials, convergence, chosen gains.

    Parameters
    ----------
    case : {1, 2}
        The paper's case.
    studies : dict
        Controller name -> its trial records (2 N of them).
    settings : FairSettings
        The settings the studies ran with.
    budget_tol : float
        Slack on the budget when choosing the gains, relative.

    Returns
    -------
    dict
        JSON-ready: ``fronts`` (per controller, the 2 N front), ``fronts_n``
        (the front of the first N), ``convergence`` (:func:`front_shift`),
        ``budget`` (the steady peak torque and chattering of the proposed
        method's ``.paper()`` gains), ``chosen`` (per controller, the front point
        of least steady RMS within that budget, or None), ``paper`` (the
        ``.paper()`` trial of each), ``nearest_paper_rms`` (for the controllers
        with a published RMS row, the five trials nearest to it).
    """
    n = settings.trials
    out: dict[str, Any] = {
        "case": case,
        "fronts": {},
        "fronts_n": {},
        "convergence": {},
        "chosen": {},
        "paper": {},
        "nearest_paper_rms": {},
    }
    proposed_paper = studies[PROPOSED[case]][0]["metrics"]
    budget = {
        "peak_tau_steady": proposed_paper["peak_tau_steady"],
        "chattering_steady": proposed_paper["chattering_steady"],
        "tol": budget_tol,
    }
    out["budget"] = budget
    for name, recs in studies.items():
        late, early = front(recs), front(recs[:n])
        out["fronts"][name] = [_slim(r) for r in late]
        out["fronts_n"][name] = [_slim(r) for r in early]
        out["convergence"][name] = front_shift(recs[:n], recs)
        pick = within_budget(
            late, budget["peak_tau_steady"], budget["chattering_steady"], budget_tol
        )
        out["chosen"][name] = None if pick is None else _slim(pick)
        out["paper"][name] = _slim(recs[0])
        out["n_diverged"] = out.get("n_diverged", {}) | {
            name: sum(r["metrics"].get("status") != "ok" for r in recs)
        }
        out["n_over_startup_cap"] = out.get("n_over_startup_cap", {}) | {
            name: sum(r["metrics"].get("status") == "ok" and not feasible(r) for r in recs)
        }
        out["startup_cap"] = recs[0]["metrics"].get("startup_cap")
        if case == 2 and name in PAPER_RMS:
            out["nearest_paper_rms"][name] = [
                _slim(r) for r in nearest_to(recs, PAPER_RMS[name])[:5]
            ]
    return out


def tune_fair(
    out: str | Path,
    settings: FairSettings | None = None,
    *,
    cases: tuple[int, ...] = (1, 2),
    workers: int = 1,
    quiet: bool = False,
) -> dict[int, Path]:
    """Run every study of the fair search and write ``fair_case<k>.json`` into ``out``.

    Parameters
    ----------
    out : path
        Output folder (created).
    settings : FairSettings, optional
        Default ``FairSettings()``: N = 400 trials per controller and case, run to 2 N.
    cases : tuple of int
        The paper's cases to search.
    workers : int
        Processes; each runs whole studies (one study is sequential, so the result
        does not depend on ``workers``).
    quiet : bool
        No progress lines.

    Returns
    -------
    dict
        Case -> the written file.
    """
    st = FairSettings() if settings is None else settings
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    for c in cases:
        if c not in CASES:
            raise ValueError(f"case must be 1 or 2, got {c!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(name, c, st, quiet) for c in cases for name in CASES[c]]
    t0 = time.perf_counter()
    if workers == 1:
        results = [_study_job(j) for j in jobs]
    else:
        ctx = mp.get_context("spawn")
        n = min(workers, len(jobs))
        with ctx.Pool(n, initializer=_worker_init, initargs=(os.getpid(),)) as pool:
            results = pool.map(_study_job, jobs, chunksize=1)
    wall = time.perf_counter() - t0
    written = {}
    for c in cases:
        studies = {name: recs for name, cc, recs, _ in results if cc == c}
        data = summarize_case(c, studies, st)
        data["provenance"] = {
            "command": "fosmc " + " ".join(sys.argv[1:])
            if sys.argv[0].endswith("fosmc")
            else "fosmc.experiments.fair.tune_fair",
            "settings": dataclasses.asdict(st),
            "sampler": f"optuna NSGAIISampler(population_size={st.population}), "
            "seed = settings.seed + 100 case + index of the controller in SPACES",
            "budget_trials": {"N": st.trials, "2N": 2 * st.trials},
            "spaces": {
                name: {k: dataclasses.asdict(p) for k, p in SPACES[name].items()}
                for name in CASES[c]
            },
            "date": datetime.date.today().isoformat(),
            "fosmc": __version__,
            "seconds": {name: round(s, 1) for name, cc, _, s in results if cc == c},
            "wall_seconds_all_cases": round(wall, 1),
            "workers": workers,
        }
        path = out / f"fair_case{c}.json"
        atomic_write_text(path, json.dumps(data, indent=1, allow_nan=True) + "\n")
        written[c] = path
    return written


def load_fair(case: int, path: str | Path | None = None) -> dict:
    """The fair-search data of Case ``case``: the shipped file, or ``path``.

    Parameters
    ----------
    case : {1, 2}
        The paper's case.
    path : path, optional
        A ``fair_case<k>.json`` written by :func:`tune_fair`; default the one
        shipped in ``fosmc/experiments/data``.
    """
    if case not in CASES:
        raise ValueError(f"case must be 1 or 2, got {case!r}")
    if path is None:
        text = resources.files("fosmc.experiments").joinpath(f"data/fair_case{case}.json")
        data = json.loads(text.read_text(encoding="utf-8"))
    else:
        p = Path(path)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{p}: cannot read fair-search data ({exc})") from None
    for key in ("case", "fronts", "chosen", "budget", "provenance"):
        if key not in data:
            raise ValueError(f"fair-search data of case {case} lacks {key!r}")
    if data["case"] != case:
        raise ValueError(f"fair-search data is for case {data['case']}, not {case}")
    return data
