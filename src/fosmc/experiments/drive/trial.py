"""One trial on the real drive: its runs over the Monte Carlo seeds, and its scores.

A trial is one controller with one estimator, run on the combined realistic
PUMA with the motors' speed limit (``fosmc realism``'s ``realistic_speed``
condition, Case 2) for each of :attr:`DriveSettings.seeds` seeds. The seeds
are the same for every trial and every controller (common random numbers):
seed k draws the controller's model error, the payload and the noise, as
:func:`fosmc.experiments.realism.conditions.setup` draws them.

Its scores are statistics over the seeds (:func:`score`):

- the objectives, all minimised (:data:`OBJECTIVES`): the worst seed's steady
  RMS error (mean over joints, window [T_w, T]), its steady chattering index
  (N m/s, mean over joints) and its time in saturation, s (any joint at its
  limit; over the whole run: the batch engine counts saturation over the run,
  so the 1 s start-up is in it);
- the start-up, bounded on equal terms as on the ideal arm (issue 24): the
  worst seed's start-up chattering is a constraint (its bound:
  :func:`startup_bound`); the start-up peak torque needs none, the drive
  clips every torque at its limit;
- beside them, for the report, the mean over seeds of each metric.

A trial in which any seed diverges is infeasible, and its objectives are
:data:`PENALTY`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ... import metrics, robots, sim
from ...sim import SimulationDiverged
from ...sim.many import Run, RunSummary, simulate_many
from ..realism import conditions as cd
from ..realism.sources import encoder_resolution
from .space import build

__all__ = [
    "CONDITION",
    "OBJECTIVES",
    "PENALTY",
    "DriveSettings",
    "objectives",
    "runs",
    "runs_of",
    "score",
    "seeds_of",
    "simulate_trials",
]

CONDITION = "realistic_speed"  # the combined realistic PUMA with the speed limit
OBJECTIVES = ("rms_steady_worst", "chattering_steady_worst", "saturated_seconds_worst")
PENALTY = (1e3, 1e12, 1e3)  # a trial with a diverged seed (dominated by every finished one)
# the metrics of every seed whose worst and mean a trial keeps
SCORED = (
    "rms_steady",
    "chattering_steady",
    "chattering_startup",
    "peak_tau_steady",
    "peak_tau_startup",
    "rms_startup",
    "settling",
    "saturated_seconds",
)
SAT_FLOOR = 1e-4  # s, one plant step: a time saturated below it is 0 in a log-space volume


@dataclasses.dataclass(frozen=True)
class DriveSettings:
    """The settings of the real-drive search.

    Parameters
    ----------
    horizon, dt : float
        Simulated time and plant step, s. The horizon is 10 s, half that of
        ``fosmc realism``, so that the fronts of five controllers at 1000 trials
        of 4 seeds fit in an hour on 2 cores (the steady window is then [1, 10] s;
        the held-out validation runs at 20 s too, to show whether a verdict hangs
        on that choice).
    t_w : float
        End of the start-up window, s.
    trials : int
        The budget of each controller; the front of the first half is kept beside
        the whole one, to show convergence.
    population : int
        NSGA-II's population size.
    seeds : int
        Monte Carlo seeds of each trial (common random numbers), >= 1.
    seed : int
        Base seed of the samplers and of the Monte Carlo seeds.
    condition : str
        The realism condition the drive is (:func:`fosmc.experiments.realism.conditions.condition`).
    startup_slack : float
        The start-up chattering bound's slack over the start trial of the proposed
        method (:func:`startup_bound`).
    """

    horizon: float = 10.0
    dt: float = 1e-4
    t_w: float = metrics.T_W
    trials: int = 1000
    population: int = 50
    seeds: int = 4
    seed: int = 0
    condition: str = CONDITION
    startup_slack: float = 0.1

    def __post_init__(self) -> None:
        for k in ("horizon", "dt", "t_w"):
            v = getattr(self, k)
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not (math.isfinite(v) and v > 0)
            ):
                raise ValueError(f"{k} must be a finite number > 0, got {v!r}")
        if not self.t_w < self.horizon:
            raise ValueError(f"t_w must be below the horizon {self.horizon:g}, got {self.t_w!r}")
        for k, lo in (("trials", 2), ("population", 2), ("seeds", 1), ("seed", 0)):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ValueError(f"{k} must be an integer >= {lo}, got {v!r}")
        cd.condition(self.condition)  # an unknown key lists the valid ones
        s = self.startup_slack
        if (
            isinstance(s, bool)
            or not isinstance(s, int | float)
            or not (math.isfinite(s) and s >= 0)
        ):
            raise ValueError(f"startup_slack must be a finite number >= 0, got {s!r}")


def seeds_of(base: int, count: int, offset: int = 0) -> list[int]:
    """The Monte Carlo seeds: ``count`` of them, from ``SeedSequence([base, offset])``.

    Parameters
    ----------
    base : int
        The search's seed.
    count : int
        How many.
    offset : int, default 0
        0 for the search's seeds; the held-out validation takes another (fresh seeds).

    Returns
    -------
    list of int
    """
    return [int(x) for x in np.random.SeedSequence([base, offset]).generate_state(count)]


def runs(
    name: str,
    params: dict[str, Any],
    st: DriveSettings,
    seeds: list[int],
    cond: cd.Condition | None = None,
) -> list[Run]:
    """The runs of one trial: the controller and estimator of ``params``, one per seed.

    Parameters
    ----------
    name : str
        The controller.
    params : dict
        The trial's values (:func:`fosmc.experiments.drive.space.build`).
    st : DriveSettings
        Horizon and step.
    seeds : list of int
        The Monte Carlo seeds.
    cond : Condition, optional
        Default ``st.condition``'s; it must have encoders.

    Returns
    -------
    list of Run
    """
    cond = cd.condition(st.condition) if cond is None else cond
    ctrl, est = build(name, params, cond.control_dt)
    return runs_of(ctrl, est, st, seeds, cond)


def runs_of(
    ctrl: Any,
    est: Any,
    st: DriveSettings,
    seeds: list[int],
    cond: cd.Condition,
    payload: float | None = None,
) -> list[Run]:
    """The runs of a controller and an estimator on a condition, one per seed.

    Parameters
    ----------
    ctrl : Controller
        The law and its gains.
    est : estimator
        The drive's estimator (:mod:`fosmc.sim.estimators`).
    st : DriveSettings
        Horizon and step.
    seeds : list of int
        The seeds; seed k draws the model error, the payload and the noise
        (:func:`fosmc.experiments.realism.conditions.setup`).
    cond : Condition
        The condition; it must have encoders.
    payload : float, optional
        A payload of this mass, kg, in place of the condition's random one.

    Returns
    -------
    list of Run
    """
    if not cond.encoder:
        raise ValueError(f"condition {cond.key!r} has no encoders, so no estimator to search")
    sensor = sim.Sensor(resolution=encoder_resolution(), estimator=est)
    out = []
    for s in seeds:
        setup = cd.setup(cond, 2, st.horizon, st.dt, s)
        plant = setup.plant if payload is None else robots.Puma560().with_payload(payload)
        kw = dict(setup.kwargs)
        kw["drive"] = dataclasses.replace(kw["drive"], sensor=sensor)
        out.append(Run(plant, ctrl, setup.scenario, nominal=setup.nominal, **kw))
    return out


def _seed_row(out: Any) -> dict[str, Any]:
    """One seed's metrics from its summary, or its divergence."""
    if isinstance(out, SimulationDiverged):
        return {"status": "diverged", "t_diverged": float(out.time), "reason": out.reason}
    if isinstance(out, Exception):
        return {"status": "error", "message": f"{type(out).__name__}: {out}"}
    assert isinstance(out, RunSummary)
    w = {k: metrics.WINDOWS.index(k) for k in ("startup", "steady")}
    horizon = float(out.settings["horizon"])
    return {
        "status": "ok",
        "rms_steady": float(np.mean(out.rms[w["steady"]])),
        "chattering_steady": float(np.mean(out.chattering[w["steady"]])),
        "chattering_startup": float(np.mean(out.chattering[w["startup"]])),
        "peak_tau_steady": float(np.max(out.peak_tau[w["steady"]])),
        "peak_tau_startup": float(np.max(out.peak_tau[w["startup"]])),
        "rms_startup": float(np.mean(out.rms[w["startup"]])),
        "settling": float(np.max(out.settling)),
        "rms_joints_steady": [float(x) for x in out.rms[w["steady"]]],
        "saturated_seconds": float(out.saturated[-1] * horizon),
    }


def score(outs: list[Any]) -> dict[str, Any]:
    """A trial's metrics over its seeds: the worst and the mean, and each seed's.

    Parameters
    ----------
    outs : list
        Per seed, :func:`~fosmc.sim.many.simulate_many`'s ``RunSummary``, divergence
        or error.

    Returns
    -------
    dict
        ``status`` ("ok"; "diverged" if any seed diverged, "error" if one raised),
        ``n_diverged``, the worst (``*_worst``) and mean (``*_mean``) of each
        metric of :data:`SCORED` (``settling``: the slowest joint's settling time
        into 1e-2 rad, s, inf if it never settles), and ``seeds`` (each seed's row).
    """
    rows = [_seed_row(o) for o in outs]
    m: dict[str, Any] = {"seeds": rows, "n_diverged": sum(r["status"] == "diverged" for r in rows)}
    if any(r["status"] == "error" for r in rows):
        return m | {"status": "error"}
    if m["n_diverged"]:
        return m | {
            "status": "diverged",
            "t_diverged_first": min(r["t_diverged"] for r in rows if r["status"] == "diverged"),
        }
    m["status"] = "ok"
    for k in SCORED:
        v = np.array([r[k] for r in rows], dtype=float)
        if k != "settling" and not np.all(np.isfinite(v)):  # a run that never settles: inf
            return m | {"status": "nonfinite", "nonfinite": k}
        m[f"{k}_worst"] = float(v.max())
        m[f"{k}_mean"] = float(v.mean())
    return m


def objectives(m: dict[str, Any]) -> tuple[float, float, float]:
    """A trial's objectives (:data:`OBJECTIVES`), :data:`PENALTY` unless it finished.

    Parameters
    ----------
    m : dict
        :func:`score`'s metrics.

    Returns
    -------
    tuple of 3 float
    """
    if m.get("status") != "ok":
        return PENALTY
    return tuple(float(m[k]) for k in OBJECTIVES)  # type: ignore[return-value]


def simulate_trials(
    runs_: list[Run], per_trial: int, t_w: float = metrics.T_W, threads: int = 1
) -> list[dict[str, Any]]:
    """Simulate the runs of several trials together; each trial's :func:`score`.

    The runs go to :func:`~fosmc.sim.many.simulate_many` with the one-run-at-a-time
    batch engine (``"runs"``: equal to :func:`fosmc.simulate` to the bit; the lane
    engine has no estimator), keeping no trace.

    Parameters
    ----------
    runs_ : list of Run
        The trials' runs, ``per_trial`` consecutive runs a trial.
    per_trial : int
        Seeds of a trial.
    t_w : float
        End of the start-up window, s.
    threads : int, default 1
        Threads of each compiled call.

    Returns
    -------
    list of dict
    """
    outs = simulate_many(
        runs_, errors="return", engine="runs", metrics_only=True, t_w=t_w, threads=threads
    )
    return [score(outs[i : i + per_trial]) for i in range(0, len(outs), per_trial)]
