"""Verdicts on the real drive: the paper's Case 2 claims and the practitioner's comparisons.

Each claim "A is better than B in X" is judged by the ideal arm's rule: each
controller's best X among its feasible trials within a budget, and A must be
better by more than 10 % (:func:`judge`). The budget is that of the proposed
method's paper gains, as on the ideal arm, here measured on the real drive:
AFoFxNTSM's start trial (the ``.paper()`` gains with the realism study's 50 Hz
filtered difference), its worst-seed values of the other two objectives
(chattering and time saturated for the RMS claim; RMS and time saturated for
the chattering claim; chattering and time saturated for the convergence claim,
which reads the worst seed's settling time), each + 10 %.

Every verdict is recomputed (:data:`SETTINGS`) with the first half of the trials,
with the mean over seeds in place of the worst seed, with a budget slack of 5 %
and 20 %, at issue 25's reference row as the budget, and at every budget of the
two searches (:func:`fosmc.experiments.paper.verdicts.compare_fronts`, with the
share each controller wins). Beside it stands the same rule on the ideal arm's
shipped fair fronts (steady window, the paper gains' budget there), so the table
says which verdicts the real drive changes; :func:`~fosmc.experiments.drive.noise.with_noise`
voids a ratio
within the search noise (:mod:`~fosmc.experiments.drive.noise`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..paper import fair
from ..paper.verdicts import (
    NOT,
    REPRODUCED,
    Verdict,
    best_within,
    claim_from_outcome,
    compare_fronts,
    pairwise,
)
from .fronts import REFERENCE, feasible

__all__ = [
    "BUDGET_TOL",
    "CLAIMS",
    "SETTINGS",
    "TIE",
    "DriveClaim",
    "best_at",
    "best_at_ideal",
    "budget_of",
    "ideal_verdict",
    "judge",
    "judge_all",
]


@dataclasses.dataclass(frozen=True)
class DriveClaim:
    """A comparison judged on the real drive.

    Attributes
    ----------
    key, claim : str
        Identifier and the claim in words.
    a, b : str
        The controller claimed better, and its rival.
    target : str
        The metric compared (without its statistic): ``rms_steady``,
        ``chattering_steady`` or ``settling``.
    ideal : tuple of (str, tuple of str) or None
        The ideal arm's target and budget for the same claim (its fair fronts), or
        None if the ideal arm has no front of ``b``.
    """

    key: str
    claim: str
    a: str
    b: str
    target: str
    ideal: tuple[str, tuple[str, ...]] | None


_BUDGET = {
    "rms_steady": ("chattering_steady", "saturated_seconds"),
    "chattering_steady": ("rms_steady", "saturated_seconds"),
    "settling": ("chattering_steady", "saturated_seconds"),
}
_IDEAL = {
    "rms_steady": ("rms_steady", ("peak_tau_steady", "chattering_steady")),
    "chattering_steady": ("chattering_steady", ("rms_steady", "peak_tau_steady")),
    "settling": ("settling", ("peak_tau_startup", "chattering_steady")),
}
_WORDS = {
    "rms_steady": "lower steady RMS",
    "chattering_steady": "smoother torque",
    "settling": "faster convergence",
}


def _claims() -> tuple[DriveClaim, ...]:
    out = [
        DriveClaim(
            "rms_case2",
            "Case 2: lower RMS tracking error than ATDENTSM",
            "AFoFxNTSM",
            "ATDENTSM",
            "rms_steady",
            _IDEAL["rms_steady"],
        ),
        DriveClaim(
            "chatter_case2",
            "Case 2: smoother control input than ATDENTSM",
            "AFoFxNTSM",
            "ATDENTSM",
            "chattering_steady",
            _IDEAL["chattering_steady"],
        ),
        DriveClaim(
            "convergence_case2",
            "Case 2: faster convergence than ATDENTSM",
            "AFoFxNTSM",
            "ATDENTSM",
            "settling",
            _IDEAL["settling"],
        ),
        DriveClaim(
            "adaptation_case2",
            "Case 2: the adaptation (34) helps, against FoFxNTSM",
            "AFoFxNTSM",
            "FoFxNTSM",
            "rms_steady",
            _IDEAL["rms_steady"],
        ),
    ]
    for rival in ("STA", "ComputedTorquePD"):
        for t in ("rms_steady", "chattering_steady"):
            out.append(
                DriveClaim(
                    f"{t.split('_')[0]}_vs_{rival}",
                    f"AFoFxNTSM: {_WORDS[t]} than {rival}",
                    "AFoFxNTSM",
                    rival,
                    t,
                    None,
                )
            )
    return tuple(out)


CLAIMS = _claims()
BUDGET_TOL = 0.1  # the budget's slack, relative
TIE = 0.1  # two best values within this factor are a tie (not reproduced)
# setting -> (which trials, statistic, budget slack, which budget)
SETTINGS: dict[str, tuple[str, str, float, str]] = {
    "first half of the trials": ("half", "worst", BUDGET_TOL, "paper"),
    "mean over seeds": ("all", "mean", BUDGET_TOL, "paper"),
    "budget slack 5 %": ("all", "worst", 0.05, "paper"),
    "budget slack 20 %": ("all", "worst", 0.2, "paper"),
    "the reference row's budget": ("all", "worst", BUDGET_TOL, "reference"),
    "every budget of the two searches": ("all", "worst", BUDGET_TOL, "every"),
}
_REF = {"rms_steady": REFERENCE["rms_steady"], "chattering_steady": REFERENCE["chattering_steady"],
        "saturated_seconds": REFERENCE["saturated_seconds"]}  # fmt: skip


def _matrix(records: list[dict], cols: list[str]) -> np.ndarray:
    rows = [[float(r["metrics"][k]) for k in cols] for r in records if feasible(r)]
    return np.array(rows, dtype=float).reshape(-1, len(cols))


def budget_of(studies: dict[str, list[dict]], c: DriveClaim, stat: str = "worst",
              which: str = "paper") -> dict[str, float]:  # fmt: skip
    """The budget of a claim: the proposed method's paper gains on the real drive, or the reference.

    Parameters
    ----------
    studies : dict
        Controller -> its trial records; the first record of the proposed method's
        study is its start trial, the paper's gains with the realism study's estimator.
    c : DriveClaim
        The claim.
    stat : {"worst", "mean"}
        The statistic over the seeds.
    which : {"paper", "reference"}
        The paper gains' values, or issue 25's reference row (:data:`~.fronts.REFERENCE`).

    Returns
    -------
    dict
        Budget column -> its bound (before the slack).
    """
    if which == "reference":
        return {f"{k}_{stat}": _REF[k] for k in _BUDGET[c.target]}
    m = studies["AFoFxNTSM"][0]["metrics"]
    return {f"{k}_{stat}": float(m[f"{k}_{stat}"]) for k in _BUDGET[c.target]}


def best_at(records: list[dict], target: str, budget: dict[str, float], tol: float) -> float:
    """The least ``target`` among the feasible records within ``budget`` (inf if none).

    Parameters
    ----------
    records : list of dict
        Trial records.
    target : str
        The metric minimised, e.g. ``"rms_steady_worst"``.
    budget : dict
        Metric -> bound; a record is within if each is <= bound (1 + tol).
    tol : float
        The slack.

    Returns
    -------
    float
    """
    cols = [target, *budget]
    return best_within(_matrix(records, cols), 0, np.array(list(budget.values())),
                       tuple(range(1, len(cols))), tol)  # fmt: skip


def _compare(studies: dict[str, list[dict]], c: DriveClaim, which: str, stat: str, tol: float,
             budget: str) -> tuple[str, str, dict]:  # fmt: skip
    pick = (lambda r: r[: len(r) // 2]) if which == "half" else (lambda r: r)
    ra, rb = pick(studies[c.a]), pick(studies[c.b])
    target = f"{c.target}_{stat}"
    if budget == "every":
        cols = [target, *(f"{k}_{stat}" for k in _BUDGET[c.target])]
        cmp = compare_fronts(_matrix(ra, cols), _matrix(rb, cols), 0, (1, 2), tol=tol, tie=TIE)
        share = cmp.a_wins / cmp.n_budgets if cmp.n_budgets else math.nan
        measured = (f"{c.a} better at {cmp.a_wins} ({share:.0%}), {c.b} at {cmp.b_wins}, tied "
                    f"at {cmp.ties} of {cmp.n_budgets} budgets; {c.b}/{c.a} "
                    f"{cmp.ratio_min:.3g}–{cmp.ratio_max:.3g}")  # fmt: skip
        return claim_from_outcome(cmp.outcome), measured, {"outcome": cmp.outcome}
    bud = budget_of(studies, c, stat, budget)
    a, b = best_at(ra, target, bud, tol), best_at(rb, target, bud, tol)
    if not math.isfinite(a):
        verdict = NOT if math.isfinite(b) else "not decidable (no point of either within it)"
    else:
        verdict = pairwise(a, b, TIE) if math.isfinite(b) else REPRODUCED
    measured = f"{c.a} {_f(a)} against {c.b} {_f(b)} ({c.target}, {stat} seed)"
    return verdict, measured, {"best_a": a, "best_b": b, "budget": bud}


def _f(x: float) -> str:
    return "none within the budget" if not math.isfinite(x) else f"{x:.3g}"


def ideal_verdict(c: DriveClaim) -> str | None:
    """The same rule on the ideal arm: its shipped Case 2 fronts at its paper gains' budget.

    The steady window; the budget is the steady metrics of AFoFxNTSM's ``.paper()``
    trial there (its peak torque and chattering, or RMS and peak torque), within 10 %.

    Parameters
    ----------
    c : DriveClaim
        The claim.

    Returns
    -------
    str or None
        The verdict, or None if the ideal arm has no front of ``c.b``.
    """
    if c.ideal is None:
        return None
    data = fair.load_fair(2)
    target, budget = c.ideal
    paper = data["paper"]["AFoFxNTSM"]["metrics"]
    bud = {k: float(paper[k]) for k in budget}
    pts = {n: [r for r in data["fronts"][n] if fair.feasible(r)] for n in (c.a, c.b)}
    a, b = (best_at_ideal(pts[n], target, bud) for n in (c.a, c.b))
    if not math.isfinite(a):
        return NOT if math.isfinite(b) else "not decidable (no point of either within it)"
    return pairwise(a, b, TIE) if math.isfinite(b) else REPRODUCED


def best_at_ideal(records: list[dict], target: str, budget: dict[str, float]) -> float:
    """:func:`best_at` on ideal-arm fair records (their metrics, no statistic over seeds).

    Parameters
    ----------
    records : list of dict
        Feasible fair-search records.
    target : str
        The metric minimised.
    budget : dict
        Metric -> bound.

    Returns
    -------
    float
    """
    cols = [target, *budget]
    m = np.array([[float(r["metrics"][k]) for k in cols] for r in records]).reshape(-1, len(cols))
    return best_within(m, 0, np.array(list(budget.values())), tuple(range(1, len(cols))),
                       BUDGET_TOL)  # fmt: skip


def judge(studies: dict[str, list[dict]], c: DriveClaim) -> Verdict:
    """One claim's verdict on the real drive, with its robustness.

    The rule of the ideal arm: each controller's best ``target`` (worst seed)
    among its feasible trials within the budget of the proposed method's paper
    gains on the real drive (:func:`budget_of`, 10 % slack); A's must be lower by
    more than 10 %. Recomputed under :data:`SETTINGS`.

    Parameters
    ----------
    studies : dict
        Controller -> its trial records (with their per-seed statistics).
    c : DriveClaim
        The claim.

    Returns
    -------
    Verdict
        ``values`` holds ``best_a``, ``best_b``, the ``budget``, ``ideal_arm`` (the same
        rule on the ideal arm's fronts, or None), ``a`` and ``b``.
    """
    verdict, measured, values = _compare(studies, c, "all", "worst", BUDGET_TOL, "paper")
    bud = ", ".join(f"{k} <= {v:.3g}" for k, v in values["budget"].items())
    rule = (f"least {c.target} (worst seed) of each within the budget of AFoFxNTSM's paper "
            f"gains on this drive ({bud}, +10 %); lower by more than 10 %")  # fmt: skip
    v = Verdict(c.key, c.claim, rule, measured, verdict,
                values | {"ideal_arm": ideal_verdict(c), "a": c.a, "b": c.b})  # fmt: skip
    for setting, (which, stat, tol, budget) in SETTINGS.items():
        sv, sm, _ = _compare(studies, c, which, stat, tol, budget)
        v.robustness.append({"setting": setting, "verdict": sv, "measured": sm})
    return v


def judge_all(studies: dict[str, list[dict]]) -> list[dict[str, Any]]:
    """Every claim of :data:`CLAIMS` whose controllers were searched, as verdicts.json entries.

    Parameters
    ----------
    studies : dict
        Controller -> its trial records (the proposed method's among them: its start
        trial sets the budget).

    Returns
    -------
    list of dict
    """
    if "AFoFxNTSM" not in studies:
        return []
    return [judge(studies, c).to_json() for c in CLAIMS if c.a in studies and c.b in studies]
