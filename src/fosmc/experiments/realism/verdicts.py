"""Each of the paper's claims, judged under each condition: still holds, or fails, and why.

The comparative claims are those of :data:`fosmc.experiments.paper.claims.COMPARATIVE`
("A is better than B on the target"). Under a condition, each is judged twice
with the same rule: with the tuned gains chosen for that claim on the fair
fronts (the verdict), and with the paper's gains (beside it). The rule, on the
cells of :func:`.study.aggregate`:

- if A diverged in a larger share of the runs than B, the claim **fails**; if
  B did, it **holds** (a controller that diverges tracks nothing);
- otherwise the medians of the target over the runs are compared: it
  **holds** if A's is lower by more than :data:`fosmc.experiments.paper.claims.TIE`
  (10 %), and **fails** if not (equal within 10 %, or B lower).

The gains are fixed: a condition can move a controller off the budget at
which its gains were chosen, and the detail gives the steady peak torque and
chattering of both so that this is visible.

"No drift of the adaptive estimates" (Figures 11-12) holds if the growth of
every l̂ over the second half is at most
:data:`fosmc.experiments.paper.one_controller_claims.DRIFT` of its final value, in every run.
"""

from __future__ import annotations

from ..paper.claims import COMPARATIVE, NAMES, TIE, UNITS
from ..paper.one_controller_claims import DRIFT
from . import controllers as ct

__all__ = ["FAILS", "HOLDS", "NOT_RUN", "claim_verdicts"]

HOLDS, FAILS, NOT_RUN = "holds", "fails", "not run"


def _med(cell: dict, key: str) -> float | None:
    return cell["metrics"][key]["median"]


def _fmt(x: float | None, unit: str = "") -> str:
    return "n/a" if x is None else f"{x:.3g}" + (f" {unit}" if unit else "")


def compare(ca: dict | None, cb: dict | None, target: str, a: str, b: str) -> tuple[str, str]:
    """The verdict on "A is better than B on ``target``" from two cells, and why.

    Parameters
    ----------
    ca, cb : dict or None
        The cells of A and B (None: no such controller).
    target : str
        The metric compared (lower is better).
    a, b : str
        Their names, for the text.
    """
    if ca is None or cb is None or "missing" in (ca["status"], cb["status"]):
        return NOT_RUN, "not run (no such gains, or the condition was not simulated)"
    ra, rb = ca["divergence_rate"], cb["divergence_rate"]
    if ra > rb:
        return FAILS, f"{a} diverged in {ca['n_diverged']}/{ca['n']} runs, {b} in " \
                      f"{cb['n_diverged']}/{cb['n']}"  # fmt: skip
    if rb > ra:
        return HOLDS, f"{b} diverged in {cb['n_diverged']}/{cb['n']} runs, {a} in " \
                      f"{ca['n_diverged']}/{ca['n']}"  # fmt: skip
    va, vb = _med(ca, target), _med(cb, target)
    if va is None or vb is None:
        return FAILS, f"both diverged in every run ({ca['n']} and {cb['n']})"
    unit = UNITS.get(target, "")
    budget = (f"; steady peak {_fmt(_med(ca, 'peak_tau_steady'))} vs "
              f"{_fmt(_med(cb, 'peak_tau_steady'))} N m, steady chattering "
              f"{_fmt(_med(ca, 'chattering_steady'))} vs {_fmt(_med(cb, 'chattering_steady'))} "
              "N m/s")  # fmt: skip
    what = f"{NAMES.get(target, target)} {a} {_fmt(va, unit)} vs {b} {_fmt(vb, unit)}"
    if va * (1.0 + TIE) < vb:
        return HOLDS, f"{what} ({vb / va:.3g}x){budget}" if va > 0 else what + budget
    if max(va, vb) <= (1.0 + TIE) * min(va, vb):
        return FAILS, f"{what}: equal within {TIE:.0%}{budget}"
    return FAILS, f"{what}: {b} is better{budget}"


def _drift(cells: list[dict]) -> tuple[str, str]:
    cells = [c for c in cells if c is not None and c["status"] != "missing"]
    if not cells:
        return NOT_RUN, "not run"
    parts, ok = [], True
    for c in cells:
        if c["n_diverged"]:
            ok = False
            parts.append(f"diverged in {c['n_diverged']}/{c['n']} runs")
            continue
        g = c["metrics"]["l_hat_growth"]["max"]
        ok = ok and g is not None and g <= DRIFT
        parts.append(f"max second-half growth {_fmt(None if g is None else 100 * g)} %")
    return (HOLDS if ok else FAILS), "; ".join(parts)


def claim_verdicts(cells: dict, conds: list, ents: list[ct.Entry]) -> list[dict]:
    """Every claim under every condition.

    Parameters
    ----------
    cells : dict
        :func:`.study.aggregate` of the study.
    conds : list of Condition
        The conditions.
    ents : list of Entry
        The controllers.

    Returns
    -------
    list of dict
        One per claim: ``key``, ``claim``, ``rule``, ``tuned`` (the entry keys
        of A and B), and ``per_condition``: condition key -> ``{"verdict",
        "why", "paper_verdict", "paper_why"}``.
    """
    out = []
    for spec in COMPARATIVE:
        ea, eb = ct.pair(ents, spec.key, "a"), ct.pair(ents, spec.key, "b")
        pa, pb = ct.paper_entry(ents, spec.case, spec.a), ct.paper_entry(ents, spec.case, spec.b)
        per = {}
        for c in conds:
            row = cells[c.key]
            ca, cb, cpa, cpb = (None if e is None else row.get(e.key) for e in (ea, eb, pa, pb))
            v, why = compare(ca, cb, spec.target, spec.a, spec.b)
            pv, pwhy = compare(cpa, cpb, spec.target, spec.a, spec.b)
            per[c.key] = {"verdict": v, "why": why, "paper_verdict": pv, "paper_why": pwhy}
        out.append({
            "key": spec.key, "claim": spec.claim,
            "rule": f"median {NAMES.get(spec.target, spec.target)} of {spec.a} lower than "
                    f"{spec.b}'s by more than {TIE:.0%} (divergence first), gains chosen "
                    "on the fair fronts for this claim",
            "tuned": {"a": ea.key if ea else None, "b": eb.key if eb else None},
            "per_condition": per,
        })  # fmt: skip
    drift_entries = [e for e in ents if e.case == 2 and e.name == "AFoFxNTSM"]
    per = {}
    for c in conds:
        v, why = _drift([cells[c.key].get(e.key) for e in drift_entries])
        per[c.key] = {"verdict": v, "why": why, "paper_verdict": v, "paper_why": why}
    out.append({
        "key": "no_drift_case2",
        "claim": "Case 2: no drift of the adaptive estimates (Figures 11-12)",
        "rule": f"growth of every l̂ over the second half <= {DRIFT:.0%} of its final value, "
                "every AFoFxNTSM run (paper and tuned gains)",
        "tuned": {"a": None, "b": None},
        "per_condition": per,
    })  # fmt: skip
    return out
