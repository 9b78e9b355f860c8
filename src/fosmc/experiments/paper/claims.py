"""The paper's comparative claims, each judged at an equal budget read off the Pareto fronts.

For a claim "A is better than B on the target objective", the budget is set
by the paper's own gains of A: their values of the other two objectives (for
the RMS claim, the steady peak torque and chattering of AFoFxNTSM.paper()).
From each controller's front the point with the best target within that
budget (+ :data:`TOL`) is chosen, and the two are compared
(:func:`fosmc.experiments.paper.verdicts.pairwise`, a tie within :data:`TIE` is no
advantage). The verdict is then recomputed:

The convergence claim is judged at the start-up peak torque and the steady
chattering of the paper's gains, since convergence happens at start-up.

- at every budget of the fronts (:func:`fosmc.experiments.paper.verdicts.compare_fronts`),
  so that a verdict that holds only at the paper's budget says so;
- on the fronts after N trials instead of 2 N (the search's convergence);
- under each setting of :data:`fosmc.experiments.paper.robustness.TOGGLES`, with the
  chosen gains simulated again.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import verdicts as vd
from .fair.fronts import usable
from .fair.space import build_controller
from .robustness import Setting

__all__ = ["COMPARATIVE", "TIE", "TOL", "Comparative", "choose", "comparative_verdict"]

TOL = 0.1  # budget slack: "the same peak torque and chattering, within 10 %"
TIE = 0.1  # a difference below 10 % is no advantage

UNITS = {
    "rms_steady": "rad",
    "chattering_steady": "N m/s",
    "peak_tau_steady": "N m",
    "peak_tau_startup": "N m",
    "settling": "s",
}
NAMES = {
    "rms_steady": "steady RMS",
    "chattering_steady": "steady chattering",
    "peak_tau_steady": "steady peak torque",
    "peak_tau_startup": "start-up peak torque",
    "settling": "settling time to 0.01 rad",
}


@dataclasses.dataclass(frozen=True)
class Comparative:
    """A claim "``a`` is better than ``b`` on ``target``" in Case ``case``.

    Parameters
    ----------
    key : str
        Its identifier in the verdicts.
    claim : str
        The claim, in words.
    case : {1, 2}
        The paper's case.
    a, b : str
        The controller claimed better, and the one it is compared with.
    target : str
        The objective compared (a key of the runs' metrics, lower is better).
    constrained : tuple of str
        The objectives held at ``a``'s paper-gains budget (+ :data:`TOL`).
    """

    key: str
    claim: str
    case: int
    a: str
    b: str
    target: str
    constrained: tuple[str, ...]


_TC = ("peak_tau_steady", "chattering_steady")
_RP = ("rms_steady", "peak_tau_steady")
# Convergence happens at start-up, so its budget is the start-up torque (and the chattering).
_SC = ("peak_tau_startup", "chattering_steady")
COMPARATIVE = (
    Comparative(
        "rms_case2",
        "Case 2: lower RMS tracking error than ATDENTSM",
        2,
        "AFoFxNTSM",
        "ATDENTSM",
        "rms_steady",
        _TC,
    ),
    Comparative(
        "chatter_case2",
        "Case 2: smoother (chatter-free) control input than ATDENTSM",
        2,
        "AFoFxNTSM",
        "ATDENTSM",
        "chattering_steady",
        _RP,
    ),
    Comparative(
        "convergence_case2",
        "Case 2: faster convergence than ATDENTSM",
        2,
        "AFoFxNTSM",
        "ATDENTSM",
        "settling",
        _SC,
    ),
    Comparative(
        "rms_case1",
        "Case 1: smaller tracking error than ATDENTSM",
        1,
        "FoFxNTSM",
        "ATDENTSM",
        "rms_steady",
        _TC,
    ),
    Comparative(
        "chatter_case1",
        "Case 1: chatter-free control input, smoother than ATDENTSM",
        1,
        "FoFxNTSM",
        "ATDENTSM",
        "chattering_steady",
        _RP,
    ),
    Comparative(
        "adaptation_case2",
        "Case 2: the adaptation (34) helps: AFoFxNTSM against FoFxNTSM with fixed, tuned bounds ι",
        2,
        "AFoFxNTSM",
        "FoFxNTSM",
        "rms_steady",
        _TC,
    ),
)


def _value(rec: dict, key: str) -> float:
    m = rec["metrics"]
    return float(m[key]) if m.get("status") == "ok" else np.inf


def _candidate(rec: dict, spec: Comparative) -> bool:
    """A finished record whose target and constrained metrics may decide (:func:`usable`)."""
    m = rec["metrics"]
    return m.get("status") == "ok" and all(
        usable(m.get(k)) for k in (spec.target, *spec.constrained)
    )


def choose(records: list[dict], spec: Comparative, budget: dict) -> dict | None:
    """The record of best ``spec.target`` within ``budget`` (+ :data:`TOL`) on the constrained.

    Parameters
    ----------
    records : list of dict
        A front (trial records of :mod:`fosmc.experiments.paper.fair.search`).
    spec : Comparative
        The claim.
    budget : dict
        Values of the constrained objectives.

    Returns
    -------
    dict or None
        The chosen record, or None if no record of the front is within the budget.
        A record with a NaN or negative target or constrained metric is never
        chosen (:func:`fosmc.experiments.paper.fair.fronts.usable`), nor is any
        record when the budget itself is NaN.
    """
    ok = [
        r
        for r in records
        if _candidate(r, spec)
        and all(_value(r, k) <= budget[k] * (1 + TOL) for k in spec.constrained)
    ]
    return min(ok, key=lambda r: _value(r, spec.target)) if ok else None


def _matrix(records: list[dict], spec: Comparative) -> np.ndarray:
    cols = (spec.target, *spec.constrained)
    rows = [[_value(r, k) for k in cols] for r in records if _candidate(r, spec)]
    return np.array(rows, dtype=float).reshape(-1, len(cols))


def _fmt(x: float) -> str:
    return f"{x:.3g}" if np.isfinite(x) else "none"


def _pair_verdict(a: float, b: float) -> str:
    if not np.isfinite(a) and not np.isfinite(b):
        return "not decidable (no point within the budget)"
    if np.isfinite(a) and np.isfinite(b) and max(a, b) <= (1 + TIE) * min(a, b):
        return f"{vd.NOT} (equal within {TIE:.0%})"
    return vd.pairwise(a, b, TIE)


def comparative_verdict(
    spec: Comparative,
    data: dict,
    rerun: dict[Setting, dict[str, dict]],
    run_name: dict[str, str],
) -> tuple[vd.Verdict, dict[str, dict | None]]:
    """Judge one comparative claim and its robustness.

    Parameters
    ----------
    spec : Comparative
        The claim.
    data : dict
        The case's fair-search data (:func:`fosmc.experiments.paper.fair.search.load_fair`).
    rerun : dict
        Setting -> run name -> metrics of the chosen gains simulated under it.
    run_name : dict
        "a" and "b" -> the names of the chosen gains' runs in ``rerun``.

    Returns
    -------
    (Verdict, chosen)
        ``chosen`` maps "a" and "b" to the chosen records (None if no point of
        that front is within the budget).
    """
    budget = {k: _value(data["paper"][spec.a], k) for k in spec.constrained}
    fa, fb = data["fronts"][spec.a], data["fronts"][spec.b]
    ca, cb = choose(fa, spec, budget), choose(fb, spec, budget)
    va = _value(ca, spec.target) if ca else np.inf
    vb = _value(cb, spec.target) if cb else np.inf
    unit, what = UNITS[spec.target], NAMES[spec.target]
    bud = ", ".join(f"{NAMES[k]} <= {budget[k]:.3g} {UNITS[k]}" for k in spec.constrained)
    rule = (
        f"{what} of the best point of each front within the budget of {spec.a}'s paper "
        f"gains ({bud}, +{TOL:.0%}); {spec.a} better by more than {TIE:.0%}"
    )

    def detail(rec):
        if rec is None:
            return "none within the budget"
        m = rec["metrics"]
        return (
            f"trial {rec['trial']}: "
            + ", ".join(f"{NAMES[k]} {_fmt(_value(rec, k))}" for k in spec.constrained)
            + f", start-up peak {m['peak_tau_startup']:.3g} N m"
        )

    measured = (
        f"{spec.a} {_fmt(va)} against {spec.b} {_fmt(vb)} {unit} "
        f"({spec.a} {detail(ca)}; {spec.b} {detail(cb)})"
    )
    v = vd.Verdict(
        spec.key,
        spec.claim,
        rule,
        measured,
        _pair_verdict(va, vb),
        values={
            "a": spec.a,
            "b": spec.b,
            "target": spec.target,
            "a_value": va,
            "b_value": vb,
            "budget": budget,
            "a_trial": ca["trial"] if ca else None,
            "b_trial": cb["trial"] if cb else None,
        },
    )
    # every budget of the fronts
    c = vd.compare_fronts(_matrix(fa, spec), _matrix(fb, spec), 0, (1, 2), TOL, TIE)
    v.robustness.append(
        {
            "setting": f"every budget of the fronts ({c.n_budgets} budgets)",
            "verdict": vd.claim_from_outcome(c.outcome),
            "measured": f"{spec.a} better at {c.a_wins}, {spec.b} at {c.b_wins}, tie at {c.ties}; "
            f"{spec.b}/{spec.a} from {_fmt(c.ratio_min)} to {_fmt(c.ratio_max)}",
            "counts": {"a": c.a_wins, "b": c.b_wins, "tie": c.ties, "budgets": c.n_budgets},
        }
    )
    # the fronts after N trials
    na = choose(data["fronts_n"][spec.a], spec, budget)
    nb = choose(data["fronts_n"][spec.b], spec, budget)
    van = _value(na, spec.target) if na else np.inf
    vbn = _value(nb, spec.target) if nb else np.inf
    n = data["provenance"]["budget_trials"]["N"]
    v.robustness.append(
        {
            "setting": f"fronts after N = {n} trials",
            "verdict": _pair_verdict(van, vbn),
            "measured": f"{_fmt(van)} against {_fmt(vbn)} {unit}",
        }
    )
    for setting, sums in rerun.items():
        key = spec.target
        if key == "rms_steady":
            key = f"rms_{setting.window}"
        ma, mb = sums.get(run_name["a"]), sums.get(run_name["b"])
        xa = float(ma[key]) if ma and ma.get("status") == "ok" else np.inf
        xb = float(mb[key]) if mb and mb.get("status") == "ok" else np.inf
        v.robustness.append(
            {
                "setting": setting.label,
                "verdict": _pair_verdict(xa, xb),
                "measured": f"{_fmt(xa)} against {_fmt(xb)} {unit}",
            }
        )
    return v, {"a": ca, "b": cb}


def chosen_controllers(spec: Comparative, chosen: dict[str, dict | None]) -> dict[str, object]:
    """The controllers of the chosen records ("a", "b"), or the paper gains where none.

    Parameters
    ----------
    spec : Comparative
        The claim.
    chosen : dict
        "a" and "b" -> chosen record or None.
    """
    out = {}
    for side, name in (("a", spec.a), ("b", spec.b)):
        rec = chosen[side]
        out[side] = build_controller(name, rec["params"]) if rec else None
    return out
