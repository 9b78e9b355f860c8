"""Verdicts on the real drive: the paper's Case 2 claims and the practitioner's comparisons.

Each claim "A is better than B in X" is judged as the ideal arm's fronts are
(:func:`fosmc.experiments.paper.verdicts.compare_fronts`): at every budget taken
from either controller's feasible trials (the other two objectives of one of
them, within 10 %), each controller's best X within it; A wins a budget if it
is better by more than 10 %. The claim holds if A wins every shared budget,
fails if B does, and otherwise depends on the budget.

On the real drive X and the budget are the search's worst-seed objectives
(:data:`~fosmc.experiments.drive.trial.OBJECTIVES`; the convergence claim reads
the worst seed's settling time at a budget of chattering and saturation).
Every verdict is recomputed (:data:`SETTINGS`) with the first half of the
trials, with the mean over seeds in place of the worst seed, and with a budget
slack of 5 % and 20 %. Beside it stands the same rule on the ideal arm's shipped
fair fronts (steady window; the budget there is the steady peak torque and
chattering), so the table says which verdicts the real drive changes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..paper import fair
from ..paper.search_noise import WITHIN_NOISE
from ..paper.verdicts import NOT, REPRODUCED, Verdict, claim_from_outcome, compare_fronts
from .fronts import feasible

__all__ = ["CLAIMS", "SETTINGS", "DriveClaim", "judge", "judge_all", "noise_margin", "with_noise"]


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
# setting -> (which trials, statistic, budget slack)
SETTINGS: dict[str, tuple[str, str, float]] = {
    "first half of the trials": ("half", "worst", 0.1),
    "mean over seeds": ("all", "mean", 0.1),
    "budget slack 5 %": ("all", "worst", 0.05),
    "budget slack 20 %": ("all", "worst", 0.2),
}


def _matrix(records: list[dict], cols: list[str]) -> np.ndarray:
    rows = [[float(r["metrics"][k]) for k in cols] for r in records if feasible(r)]
    return np.array(rows, dtype=float).reshape(-1, len(cols))


def _compare(
    studies: dict[str, list[dict]], c: DriveClaim, which: str, stat: str, tol: float
) -> tuple[str, str, dict]:
    cols = [f"{k}_{stat}" for k in (c.target, *_BUDGET[c.target])]
    pick = (lambda r: r[: len(r) // 2]) if which == "half" else (lambda r: r)
    cmp = compare_fronts(
        _matrix(pick(studies[c.a]), cols),
        _matrix(pick(studies[c.b]), cols),
        0,
        (1, 2),
        tol=tol,
        tie=0.1,
    )
    verdict = claim_from_outcome(cmp.outcome)
    measured = (
        f"{c.a} better at {cmp.a_wins}, {c.b} at {cmp.b_wins}, tied at {cmp.ties} of "
        f"{cmp.n_budgets} budgets; {c.b}/{c.a} ratio {cmp.ratio_min:.3g}–"
        f"{cmp.ratio_max:.3g}"
    )
    values = {
        "outcome": cmp.outcome,
        "n_budgets": cmp.n_budgets,
        "a_wins": cmp.a_wins,
        "b_wins": cmp.b_wins,
        "ties": cmp.ties,
        "ratio_min": cmp.ratio_min,
        "ratio_max": cmp.ratio_max,
    }
    return verdict, measured, values


def ideal_verdict(c: DriveClaim) -> str | None:
    """The same rule on the ideal arm's shipped Case 2 fair fronts (every trial on a front).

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
    cols = [target, *budget]

    def mat(name: str) -> np.ndarray:
        pts = [r for r in data["fronts"][name] if fair.feasible(r)]
        return np.array([[float(r["metrics"][k]) for k in cols] for r in pts]).reshape(-1, 3)

    cmp = compare_fronts(mat(c.a), mat(c.b), 0, (1, 2), tol=0.1, tie=0.1)
    return claim_from_outcome(cmp.outcome)


def judge(studies: dict[str, list[dict]], c: DriveClaim) -> Verdict:
    """One claim's verdict on the real drive, with its robustness.

    Parameters
    ----------
    studies : dict
        Controller -> its trial records (with their per-seed statistics).
    c : DriveClaim
        The claim.

    Returns
    -------
    Verdict
        ``values`` holds the comparison and ``ideal_arm`` (the same rule on the
        ideal arm's fronts, or None).
    """
    verdict, measured, values = _compare(studies, c, "all", "worst", 0.1)
    rule = (
        f"{c.target} (worst of the seeds) at equal budgets of "
        f"{' and '.join(_BUDGET[c.target])}, each within 10 %, over every feasible trial"
    )
    v = Verdict(
        c.key,
        c.claim,
        rule,
        measured,
        verdict,
        values | {"ideal_arm": ideal_verdict(c), "a": c.a, "b": c.b},
    )
    for setting, (which, stat, tol) in SETTINGS.items():
        sv, sm, _ = _compare(studies, c, which, stat, tol)
        v.robustness.append({"setting": setting, "verdict": sv, "measured": sm})
    return v


def judge_all(studies: dict[str, list[dict]]) -> list[dict[str, Any]]:
    """Every claim of :data:`CLAIMS` whose controllers were searched, as verdicts.json entries.

    Parameters
    ----------
    studies : dict
        Controller -> its trial records.

    Returns
    -------
    list of dict
    """
    return [judge(studies, c).to_json() for c in CLAIMS if c.a in studies and c.b in studies]


def _front_move(a: list[dict], b: list[dict], target: str) -> float:
    """How far one controller's best ``target`` moved between two point sets, at equal budgets."""
    cols = [f"{k}_worst" for k in (target, *_BUDGET[target])]
    cmp = compare_fronts(_matrix(a, cols), _matrix(b, cols), 0, (1, 2), tol=0.1, tie=0.0)
    if cmp.n_budgets == 0 or not np.isfinite(cmp.ratio_min):
        return math.inf
    return float(max(cmp.ratio_max, 1.0 / cmp.ratio_min, 1.0))


def noise_margin(runs: list[dict], name: str, target: str) -> float:
    """The factor by which ``name``'s front moved in ``target`` between searches, >= 1.

    Parameters
    ----------
    runs : list of dict
        Two or more searches' data (``drive_fronts.json``), or one; each
        contributes its front, and the first one also its front after half the
        trials (``front_half_points``, where kept).
    name : str
        The controller.
    target : str
        The metric (``rms_steady``, ``chattering_steady``; ``settling`` is no
        objective of the fronts and gets the largest margin of the other two).

    Returns
    -------
    float
        The largest move, over every pair of searches, of the best ``target`` at
        a shared budget (1: no move; inf: no shared budget).
    """
    if target == "settling":
        return max(noise_margin(runs, name, t) for t in ("rms_steady", "chattering_steady"))
    sets = [d["controllers"][name]["front"] for d in runs if name in d["controllers"]]
    moves = [
        _front_move(sets[i], sets[j], target)
        for i in range(len(sets))
        for j in range(i + 1, len(sets))
    ]
    return max(moves, default=1.0)


def with_noise(entries: list[dict], runs: list[dict]) -> list[dict]:
    """The verdicts with their search-noise margins: a ratio within the margin is void.

    A verdict "reproduced" whose largest ratio (B over A) is within the larger
    margin of the two controllers, or "not reproduced" whose smallest is within
    it, becomes :data:`~fosmc.experiments.paper.search_noise.WITHIN_NOISE`.

    Parameters
    ----------
    entries : list of dict
        verdicts.json entries (:func:`judge_all`).
    runs : list of dict
        The searches' data: the one judged first, then its repeats with other seeds.

    Returns
    -------
    list of dict
        Copies, with ``search_noise`` (the margin) and, where void,
        ``verdict_before_noise``.
    """
    out = []
    for e in entries:
        c = next(x for x in CLAIMS if x.key == e["key"])
        margin = max(noise_margin(runs, c.a, c.target), noise_margin(runs, c.b, c.target))
        e = dict(e) | {"search_noise": margin}
        v = e["values"]
        if len(runs) > 1 and v["n_budgets"]:
            strongest = v["ratio_max"] if e["verdict"] == REPRODUCED else 1.0 / v["ratio_min"]
            if (
                e["verdict"] in (REPRODUCED, NOT)
                and v["outcome"] in ("a", "b")
                and (strongest <= margin)
            ):
                e["verdict_before_noise"] = e["verdict"]
                e["verdict"] = WITHIN_NOISE
        out.append(e)
    return out
