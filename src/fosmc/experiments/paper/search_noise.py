"""Search noise: how far a verdict's chosen points still move, and the ratios it makes void.

A verdict reads one point off each controller's front (the least steady RMS
within a budget, say). If more search moves that point, a ratio between two
controllers smaller than the move is the search's, not the controllers'
(issue 24: a local search of ~350 runs moved AFoFxNTSM's chosen RMS 4.8 times
and turned a 3.6 times verdict into 1.3 times).

- :func:`movement`: the factor (>= 1) by which a chosen value moved between two
  searches (the N and 2 N fronts; before and after a local refinement);
- :func:`noise_margin`: a comparison's margin, the largest movement of any of
  its controllers' chosen points over every source (stated as the rule: the
  ratio of two controllers is trusted only beyond the worst move of either);
- :func:`judge`: the verdict, or :data:`WITHIN_NOISE` where the ratio lies
  within the margin.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["WITHIN_NOISE", "chosen_movement", "judge", "movement", "noise_margin",
           "within_noise"]  # fmt: skip

WITHIN_NOISE = "within search noise"


def movement(before: float, after: float) -> float:
    """The factor by which a chosen value moved: max(after/before, before/after), >= 1.

    Parameters
    ----------
    before, after : float
        The chosen value (an RMS, say: > 0) in two searches.

    Returns
    -------
    float
        1.0 for no move; ``inf`` if one is missing (``inf`` or NaN: no point was
        within the budget) and the other is not.

    Raises
    ------
    ValueError
        If a value is <= 0 (a move factor needs two positive values).
    """
    a, b = float(before), float(after)
    finite = [math.isfinite(v) for v in (a, b)]
    if not all(finite):
        return 1.0 if not any(finite) else math.inf
    if a <= 0 or b <= 0:
        raise ValueError(f"a movement needs two values > 0, got {before!r} and {after!r}")
    return max(a / b, b / a)


def noise_margin(movements: Iterable[float]) -> float:
    """The margin of a comparison: the largest of its chosen points' movements.

    Parameters
    ----------
    movements : iterable of float
        :func:`movement` of each compared controller's chosen point, from each
        source (N vs 2 N, the refinement).

    Returns
    -------
    float
        The largest, >= 1 (1.0 for none: no evidence of noise).

    Raises
    ------
    ValueError
        If a movement is below 1 or NaN.
    """
    out = 1.0
    for m in movements:
        m = float(m)
        if math.isnan(m) or m < 1.0:
            raise ValueError(f"a movement is a factor >= 1, got {m!r}")
        out = max(out, m)
    return out


def within_noise(ratio: float, margin: float) -> bool:
    """Whether a ratio of two controllers' values lies within the search's margin.

    Parameters
    ----------
    ratio : float
        B's value over A's (> 0); 1/ratio counts the same.
    margin : float
        :func:`noise_margin`, >= 1.

    Returns
    -------
    bool
        ``max(ratio, 1/ratio) <= margin``; a NaN ratio is within any margin (no
        evidence either way), an infinite one within none but an infinite margin.
    """
    r = float(ratio)
    if math.isnan(r):
        return True
    if r <= 0:
        return math.isinf(margin)
    return max(r, 1.0 / r) <= float(margin)


def judge(verdict: str, ratio: float, margin: float) -> str:
    """``verdict``, or :data:`WITHIN_NOISE` where ``ratio`` lies within ``margin``.

    Parameters
    ----------
    verdict : str
        What the comparison found ("reproduced", "not reproduced", ...).
    ratio : float
        The ratio the verdict rests on (B's value over A's).
    margin : float
        :func:`noise_margin` of the compared controllers.

    Returns
    -------
    str
        The verdict as it stands against the search's own noise.
    """
    return WITHIN_NOISE if within_noise(ratio, margin) else verdict


def chosen_movement(
    front_n: list[Mapping[str, Any]],
    front_2n: list[Mapping[str, Any]],
    pick: Any,
    key: str = "rms_steady",
) -> dict[str, float]:
    """How far a chosen point moved from the N front to the 2 N front.

    Parameters
    ----------
    front_n, front_2n : list of dict
        The fronts after N and 2 N trials (trial records).
    pick : callable
        ``pick(front) -> record or None``: the verdict's choice on a front (a
        ``within_budget`` with the verdict's budget, say).
    key : str, default "rms_steady"
        The metric the verdict compares.

    Returns
    -------
    dict
        ``{"n": value at N, "2n": value at 2 N, "movement": factor}``, ``inf`` for a
        value where nothing was chosen.
    """
    vals = []
    for fr in (front_n, front_2n):
        rec = pick(fr)
        vals.append(math.inf if rec is None else float(rec["metrics"][key]))
    return {"n": vals[0], "2n": vals[1], "movement": movement(vals[0], vals[1])}
