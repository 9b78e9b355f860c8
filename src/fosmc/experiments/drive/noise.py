"""Search noise of the real-drive verdicts: how far a best value moves when the search is repeated.

A verdict compares two controllers' best values within a budget. If the same
search, run again with another seed (its samplers' and its Monte Carlo seeds),
moves a controller's best value by a factor m, a ratio between the two
controllers within m is the search's, not the controllers'
(:func:`noise_margin`, :func:`with_noise`; the rule of the ideal arm's
:mod:`fosmc.experiments.paper.search_noise`).
"""

from __future__ import annotations

import math

from ..paper.search_noise import WITHIN_NOISE
from ..paper.verdicts import NOT, REPRODUCED
from .verdicts import BUDGET_TOL, CLAIMS, best_at

__all__ = ["noise_margin", "with_noise"]


def noise_margin(runs: list[dict], name: str, target: str, budget: dict[str, float]) -> float:
    """The factor by which ``name``'s best ``target`` at ``budget`` moved between searches, >= 1.

    Parameters
    ----------
    runs : list of dict
        Two or more searches' data (``drive_fronts.json``): the search and its
        repeats with other seeds. Each gives its front.
    name : str
        The controller.
    target : str
        The metric (``rms_steady``, ``chattering_steady`` or ``settling``; the fronts
        keep every metric of their points, so a front's best settling within the
        budget is read too).
    budget : dict
        The claim's budget (worst-seed metric -> bound).

    Returns
    -------
    float
        The largest movement max(x/y, y/x) over every pair of searches (1: none;
        inf: a point within the budget in one search and none in another).
    """
    best = [best_at(d["controllers"][name]["front"], f"{target}_worst", budget, BUDGET_TOL)
            for d in runs if name in d["controllers"]]  # fmt: skip
    moves = []
    for i in range(len(best)):
        for j in range(i + 1, len(best)):
            x, y = best[i], best[j]
            if math.isfinite(x) and math.isfinite(y) and x > 0 and y > 0:
                moves.append(max(x / y, y / x))
            elif math.isfinite(x) != math.isfinite(y):
                moves.append(math.inf)
    return max(moves, default=1.0)


def with_noise(entries: list[dict], runs: list[dict]) -> list[dict]:
    """The verdicts with their search-noise margins: a ratio within the margin is void.

    A verdict "reproduced" or "not reproduced" whose ratio of the two best values
    (the larger over the smaller) is within the larger margin of the two
    controllers becomes :data:`~fosmc.experiments.paper.search_noise.WITHIN_NOISE`.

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
        v = e["values"]
        margin = max(noise_margin(runs, n, c.target, v["budget"]) for n in (c.a, c.b))
        e = dict(e) | {"search_noise": margin}
        a, b = v["best_a"], v["best_b"]
        if len(runs) > 1 and e["verdict"] in (REPRODUCED, NOT) and all(
                math.isfinite(x) and x > 0 for x in (a, b)):  # fmt: skip
            if max(a / b, b / a) <= margin:
                e["verdict_before_noise"] = e["verdict"]
                e["verdict"] = WITHIN_NOISE
        out.append(e)
    return out
