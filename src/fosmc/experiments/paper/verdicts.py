"""Verdicts on the paper's claims: equal-budget comparisons of Pareto fronts, and robustness.

A comparative claim such as "A has a lower RMS error than B" means nothing
without a budget: a lower RMS can be bought with torque or with chattering.
:func:`compare_fronts` reads it off the two controllers' Pareto fronts. For
every budget taken from either front (the other objectives of one of its
points), it takes each controller's best value of the target objective among
its points that stay within that budget (within a relative slack ``tol``), and
compares the two. A claim holds at equal budgets if A is better at every
budget where both controllers have a point; it fails if B is better at every
such budget; otherwise it depends on the budget, and the comparison says
where.

A :class:`Verdict` carries the claim, the rule, the measured values, the
verdict, and its robustness: the same rule recomputed under other settings
(control period, fractional method, first-sample treatment, readings of what
the paper leaves unstated). A verdict that holds under all of them is robust;
one that flips says on what it depends, with the values.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["FrontComparison", "Verdict", "best_within", "compare_fronts", "pairwise"]

REPRODUCED, PARTLY, NOT = "reproduced", "partly reproduced", "not reproduced"
DEPENDS = "depends on the budget"


def best_within(
    points: np.ndarray, target: int, budget: np.ndarray, constrained: tuple[int, ...], tol: float
) -> float:
    """The least ``points[:, target]`` among rows within ``budget`` on ``constrained``.

    Parameters
    ----------
    points : ndarray, shape (m, k)
        Objective values of a front, all minimised.
    target : int
        Column to minimise.
    budget : ndarray, shape (len(constrained),)
        The budget on the constrained columns.
    constrained : tuple of int
        Columns held within the budget.
    tol : float
        Relative slack: a row is within budget if each constrained value is
        <= budget (1 + tol).

    Returns
    -------
    float
        The best target value, or ``inf`` if no row is within the budget. A row
        with a NaN or negative value in the target or a constrained column is
        never taken: such a value cannot be a best point.
    """
    p = np.asarray(points, dtype=float)
    if p.size == 0:
        return np.inf
    cols = p[:, [target, *constrained]]
    sane = np.all(~np.isnan(cols) & (cols >= 0), axis=1)
    ok = sane & np.all(p[:, list(constrained)] <= np.asarray(budget) * (1.0 + tol), axis=1)
    return float(p[ok, target].min()) if np.any(ok) else np.inf


@dataclasses.dataclass(frozen=True)
class FrontComparison:
    """The outcome of :func:`compare_fronts`.

    Attributes
    ----------
    outcome : {"a", "b", "depends", "tie", "no overlap"}
        "a": A is better at every shared budget where they differ (by more
        than the tie margin); "b": B is; "depends": each is better at some
        budget; "tie": within the margin everywhere; "no overlap": no budget
        at which both have a point.
    n_budgets, a_wins, b_wins, ties : int
        Counts over the budgets where both have a point.
    ratio_min, ratio_max : float
        Range of best_B / best_A of the target over those budgets (> 1 means A
        is better there).
    rows : list of dict
        Each budget: its values, best_A, best_B, ratio.
    """

    outcome: str
    n_budgets: int
    a_wins: int
    b_wins: int
    ties: int
    ratio_min: float
    ratio_max: float
    rows: list[dict]


def compare_fronts(
    a: np.ndarray,
    b: np.ndarray,
    target: int = 0,
    constrained: tuple[int, ...] = (1, 2),
    tol: float = 0.1,
    tie: float = 0.1,
) -> FrontComparison:
    """Compare two fronts on ``target`` at equal budgets on the ``constrained`` objectives.

    Parameters
    ----------
    a, b : ndarray, shape (m, k)
        The fronts (any point set: dominated points never change the result).
    target : int
        The objective compared, e.g. 0 for the steady RMS.
    constrained : tuple of int
        The objectives that define the budget, e.g. (1, 2) for peak torque and
        chattering.
    tol : float, default 0.1
        Budget slack: "the same peak torque and chattering, within 10 %".
    tie : float, default 0.1
        A budget where best_A and best_B differ by less than this factor counts
        as a tie.

    Returns
    -------
    FrontComparison
    """
    a = np.asarray(a, dtype=float).reshape(-1, np.shape(a)[-1] if np.size(a) else 1)
    b = np.asarray(b, dtype=float).reshape(-1, np.shape(b)[-1] if np.size(b) else 1)
    budgets = [row[list(constrained)] for row in (*a, *b)]
    rows, ratios = [], []
    a_wins = b_wins = ties = 0
    for bud in budgets:
        ra = best_within(a, target, bud, constrained, tol)
        rb = best_within(b, target, bud, constrained, tol)
        if not (np.isfinite(ra) and np.isfinite(rb)):
            continue
        ratio = rb / ra if ra > 0 else (np.inf if rb > 0 else 1.0)
        ratios.append(ratio)
        if ratio > 1.0 + tie:
            a_wins += 1
        elif ratio < 1.0 / (1.0 + tie):
            b_wins += 1
        else:
            ties += 1
        rows.append(
            {"budget": [float(v) for v in bud], "best_a": ra, "best_b": rb, "ratio": float(ratio)}
        )
    n = len(rows)
    if n == 0:
        outcome = "no overlap"
    elif a_wins and not b_wins:
        outcome = "a"
    elif b_wins and not a_wins:
        outcome = "b"
    elif a_wins and b_wins:
        outcome = "depends"
    else:
        outcome = "tie"
    return FrontComparison(
        outcome,
        n,
        a_wins,
        b_wins,
        ties,
        float(min(ratios)) if ratios else np.nan,
        float(max(ratios)) if ratios else np.nan,
        rows,
    )


def claim_from_outcome(outcome: str) -> str:
    """The verdict on "A is better than B" from a :class:`FrontComparison` outcome.

    Parameters
    ----------
    outcome : str
        :attr:`FrontComparison.outcome`.
    """
    return {
        "a": REPRODUCED,
        "b": NOT,
        "depends": DEPENDS,
        "tie": NOT,
        "no overlap": "not decidable (no shared budget)",
    }[outcome]


def pairwise(a: float, b: float, tie: float = 0.0) -> str:
    """The verdict on "A's value is lower than B's" for two numbers (lower is better).

    Parameters
    ----------
    a, b : float
        The two values.
    tie : float
        Relative margin within which the values count as equal (then: not reproduced).

    Returns
    -------
    str
        ``"reproduced"`` or ``"not reproduced"``.
    """
    if not (np.isfinite(a) or np.isfinite(b)):
        return NOT
    return REPRODUCED if a * (1.0 + tie) < b else NOT


@dataclasses.dataclass
class Verdict:
    """One claim of the paper, the rule that judges it, what was measured, and the verdict.

    Attributes
    ----------
    key : str
        A short identifier, e.g. ``"rms_case2"``.
    claim, rule, measured : str
        The claim as the paper makes it, the rule applied, and the measured
        values as text.
    verdict : str
        "reproduced", "partly reproduced", "not reproduced", or "depends on …".
    values : dict
        The measured numbers behind ``measured``.
    robustness : list of dict
        ``{"setting", "verdict", "measured"}`` for each setting the rule was
        recomputed under.
    """

    key: str
    claim: str
    rule: str
    measured: str
    verdict: str
    values: dict[str, Any] = dataclasses.field(default_factory=dict)
    robustness: list[dict] = dataclasses.field(default_factory=list)

    @property
    def robust(self) -> bool:
        """True if every recomputed setting gives the same verdict."""
        return all(r["verdict"] == self.verdict for r in self.robustness)

    def robustness_summary(self) -> str:
        """ "robust (n settings)", or "depends on X: …" naming the settings that flip it.

        Returns
        -------
        str
            The summary ("not checked" if there are no settings).
        """
        if not self.robustness:
            return "not checked"
        if self.robust:
            return f"robust ({len(self.robustness)} settings)"
        flips = [
            f"{r['setting']}: {r['verdict']} ({r['measured']})"
            for r in self.robustness
            if r["verdict"] != self.verdict
        ]
        return "depends on " + "; ".join(flips)

    def to_json(self) -> dict:
        """A JSON-ready dict (the entries of ``verdicts.json``).

        Returns
        -------
        dict
            The verdict's fields and its robustness summary.
        """
        return {
            "key": self.key,
            "claim": self.claim,
            "rule": self.rule,
            "measured": self.measured,
            "values": self.values,
            "verdict": self.verdict,
            "robust": self.robust,
            "robustness": self.robustness,
            "robustness_summary": self.robustness_summary(),
        }
