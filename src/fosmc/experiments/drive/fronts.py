"""The real-drive fronts: feasibility, Pareto fronts, convergence and the choices on them.

A trial record is ``{"trial", "params", "metrics"}`` of
:func:`fosmc.experiments.drive.study.run_study`. It is feasible if every seed
finished with finite metrics and its start-up chattering kept within the bound
(``startup_violation <= 0``). Its objectives are
:data:`~fosmc.experiments.drive.trial.OBJECTIVES`.

Convergence (:func:`convergence`) compares the front of the first half of the
trials with the whole one, in log10 objective space (decades³), as the ideal
arm's :func:`fosmc.experiments.paper.fair.front_shift` does; a time in
saturation below :data:`~fosmc.experiments.drive.trial.SAT_FLOOR` counts as it.

The choices (:data:`RULES`, :func:`choose`) are the questions a practitioner
asks of a front, each answered on every controller's front by the same rule.
"""

from __future__ import annotations

import math

import numpy as np

from ..paper.fair.fronts import log_shift, pareto_mask
from .trial import OBJECTIVES, SAT_FLOOR

__all__ = ["REFERENCE", "RULES", "choose", "convergence", "feasible", "front"]

# Today's best combined-realistic row, as issue 25 states it (tuned AFoFxNTSM, chatter_case2,
# fosmc realism of 2026-12-22): steady RMS, rad; steady chattering, N m/s; time saturated, s.
REFERENCE = {"rms_steady": 5.76e-4, "chattering_steady": 3.56e4, "saturated_seconds": 1.22}

# name -> (what it answers, the objective minimised, {objective: upper bound} or a factor)
RULES: dict[str, tuple[str, str, dict[str, float]]] = {
    "smooth": (
        "least chattering at no worse RMS and less saturation than the reference row",
        "chattering_steady_worst",
        {
            "rms_steady_worst": REFERENCE["rms_steady"],
            "saturated_seconds_worst": REFERENCE["saturated_seconds"],
        },
    ),
    "accurate": (
        "least RMS at no more chattering and saturation than the reference row",
        "rms_steady_worst",
        {
            "chattering_steady_worst": REFERENCE["chattering_steady"],
            "saturated_seconds_worst": REFERENCE["saturated_seconds"],
        },
    ),
    "target": (
        "least RMS at 10 times less chattering than the reference row, and less "
        "saturation (issue 25's target)",
        "rms_steady_worst",
        {
            "chattering_steady_worst": REFERENCE["chattering_steady"] / 10,
            "saturated_seconds_worst": REFERENCE["saturated_seconds"],
        },
    ),
}


def feasible(rec: dict) -> bool:
    """True if every seed finished, the objectives are finite and the start-up is within bound.

    Parameters
    ----------
    rec : dict
        A trial record.

    Returns
    -------
    bool
    """
    m = rec["metrics"]
    if m.get("status") != "ok":
        return False
    vals = [m.get(k) for k in OBJECTIVES]
    if not all(isinstance(v, int | float) and math.isfinite(v) and v >= 0 for v in vals):
        return False
    v = m.get("startup_violation", math.inf)
    return isinstance(v, int | float) and v <= 0.0


def _points(records: list[dict]) -> np.ndarray:
    return np.array([[float(r["metrics"][k]) for k in OBJECTIVES] for r in records])


def front(records: list[dict]) -> list[dict]:
    """The non-dominated feasible records, in trial order.

    Parameters
    ----------
    records : list of dict
        Trial records.

    Returns
    -------
    list of dict
        The front (empty if no record is feasible).
    """
    ok = [r for r in records if feasible(r)]
    if not ok:
        return []
    mask = pareto_mask(_points(ok))
    return [r for r, keep in zip(ok, mask, strict=True) if keep]


def _log(p: np.ndarray) -> np.ndarray:
    q = p.copy()
    q[:, 2] = np.maximum(q[:, 2], SAT_FLOOR)
    return np.log10(np.maximum(q, 1e-300))


def convergence(records: list[dict]) -> dict[str, float]:
    """How far the second half of the budget moved the front, in decades.

    :func:`fosmc.experiments.paper.fair.fronts.log_shift` of the first half of the
    trials against all of them, in log10 objective space (a time saturated below
    :data:`~fosmc.experiments.drive.trial.SAT_FLOOR` counts as it).

    Parameters
    ----------
    records : list of dict
        All the trials of a study, in trial order.

    Returns
    -------
    dict
        ``hv_early`` and ``hv_late`` (the hypervolumes of the half and whole fronts,
        decades³, against one decade beyond the worst finite objective of all the
        trials), ``relative`` = (late - early) / late, and ``epsilon``, the additive
        ε-indicator in decades (0 if the half front already dominates the whole one).
    """
    half = [r for r in records[: len(records) // 2] if feasible(r)]
    every = [r for r in records if feasible(r)]
    if not half or not every:
        return log_shift(np.zeros((0, 3)), np.zeros((0, 3)))
    return log_shift(_log(_points(half)), _log(_points(every)))


def choose(records: list[dict], rule: str) -> dict | None:
    """The feasible record a rule of :data:`RULES` picks, or None if none meets its bounds.

    Parameters
    ----------
    records : list of dict
        Trial records (a front, or all of a study's).
    rule : str
        A key of :data:`RULES`.

    Returns
    -------
    dict or None
    """
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r}; valid are {', '.join(RULES)}")
    _, key, bounds = RULES[rule]
    ok = [
        r for r in records if feasible(r) and all(r["metrics"][k] <= b for k, b in bounds.items())
    ]
    return min(ok, key=lambda r: (r["metrics"][key], r["trial"])) if ok else None
