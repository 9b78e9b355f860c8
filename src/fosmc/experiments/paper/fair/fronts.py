"""Pareto fronts of the fair search: dominance, hypervolume, convergence, choice on a front.

The objectives of a trial record are those of :data:`fosmc.metrics.OBJECTIVES`
(all minimised; :data:`PENALTY` for a run that diverged). :func:`pareto_mask`
and :func:`hypervolume` work on objective values; :func:`front`,
:func:`front_shift`, :func:`within_budget` and :func:`nearest_to` on trial
records (``{"trial", "params", "metrics"}``), of which only the
:func:`feasible` ones count.
"""

from __future__ import annotations

import math

import numpy as np

from .... import metrics

__all__ = [
    "PENALTY",
    "feasible",
    "front",
    "front_shift",
    "hypervolume",
    "log_shift",
    "nearest_to",
    "pareto_mask",
    "usable",
    "within_budget",
]

PENALTY = (1e3, 1e9, 1e9)  # objectives of a run that diverged (dominated by every real run)


def _objectives(m: dict) -> tuple[float, float, float]:
    if m.get("status") != "ok":
        return PENALTY
    return tuple(float(m[k]) for k in metrics.OBJECTIVES)  # type: ignore[return-value]


def usable(x: object) -> bool:
    """True if ``x`` is a metric that may decide a choice: a number >= 0, not NaN.

    +inf is usable (a run that never settles; it is never chosen over a finite
    value); NaN, -inf, a negative number or a non-number is not, wherever it came
    from, so that it can never be picked as the best point of a front.

    Parameters
    ----------
    x : object
        A metric's value.

    Returns
    -------
    bool
    """
    if isinstance(x, bool) or not isinstance(x, int | float | np.floating | np.integer):
        return False
    try:
        return not math.isnan(x) and x >= 0
    except OverflowError:  # an integer beyond the range of a float
        return False


def feasible(rec: dict) -> bool:
    """True if the run finished, kept within its start-up bound, and has usable objectives.

    The bound is the record's ``startup_violation`` (<= 0, the search's rule), or,
    in a record without it (a search before issue 24), its ``startup_cap``; and its
    ``startup_chattering_violation`` (<= 0), where the search bounded the start-up
    chattering.

    Parameters
    ----------
    rec : dict
        A trial record.

    Returns
    -------
    bool
        Whether the record may be on a front: its objectives and start-up peak
        are finite and :func:`usable`.
    """
    m = rec["metrics"]
    if m.get("status") != "ok":
        return False
    values = [m.get(k) for k in metrics.OBJECTIVES] + [m.get("peak_tau_startup", 0.0)]
    if not all(usable(v) and math.isfinite(v) for v in values):
        return False
    for k in ("startup_violation", "startup_chattering_violation"):  # the search's rules
        v = m.get(k, -1.0)
        if not (isinstance(v, int | float) and not isinstance(v, bool) and v <= 0.0):
            return False
    if "startup_violation" in m:  # the rule the search applied (issue 24: "physical")
        return True
    return m.get("peak_tau_startup", 0.0) <= m.get("startup_cap", math.inf)


def pareto_mask(points: np.ndarray) -> np.ndarray:
    """Boolean mask of the non-dominated rows of ``points`` (m, k), all objectives minimised.

    A row is dominated if another is <= in every objective and < in one.
    Duplicated rows are all kept.

    Parameters
    ----------
    points : ndarray, shape (m, k)
        Objective values.

    Returns
    -------
    ndarray of bool, shape (m,)
        True for the non-dominated rows.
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

    Returns
    -------
    float
        The dominated volume, >= 0 (0 if no point is below ``ref``).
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
    return log_shift(a, b)


def log_shift(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """:func:`front_shift` of two point sets already in log10 objective space.

    Parameters
    ----------
    a, b : ndarray, shape (m, k)
        The early and late trials' log10 objectives (any points; only their
        fronts count).

    Returns
    -------
    dict
        ``hv_early``, ``hv_late``, ``relative`` and ``epsilon``, as :func:`front_shift`.
    """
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


def front(records: list[dict], rms: str = "rms_steady") -> list[dict]:
    """The non-dominated feasible records (finished, within the start-up cap), in trial order.

    Parameters
    ----------
    records : list of dict
        Trial records of :func:`run_study`.
    rms : {"rms_steady", "rms_whole"}, default "rms_steady"
        The RMS objective beside the steady peak torque and chattering: the
        search's own (steady), or the whole run's (the window of the paper's
        RMS table; the front of the same trials, not itself searched).

    Returns
    -------
    list of dict
        The records of the front (empty if none is feasible).
    """
    if rms not in ("rms_steady", "rms_whole"):
        raise ValueError(f"rms must be 'rms_steady' or 'rms_whole', got {rms!r}")
    ok = [r for r in records if feasible(r) and usable(r["metrics"].get(rms))]
    if not ok:
        return []
    cols = (rms, *metrics.OBJECTIVES[1:])
    mask = pareto_mask(np.array([[float(r["metrics"][k]) for k in cols] for r in ok]))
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

    Returns
    -------
    dict or None
        The record, or None if none is within the budget.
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

    Returns
    -------
    list of dict
        The finished records with a finite whole-run RMS > 0 on every joint, nearest first.
    """

    def finite_rms(r):
        v = [r["metrics"].get(f"rms{j + 1}_whole") for j in range(len(rms_target))]
        return all(usable(x) and 0 < x < math.inf for x in v)

    ok = [r for r in records if r["metrics"].get("status") == "ok" and finite_rms(r)]

    def dist(r):
        return max(
            abs(math.log(r["metrics"][f"rms{j + 1}_whole"] / t)) for j, t in enumerate(rms_target)
        )

    return sorted(ok, key=dist)


def slim(r: dict) -> dict:
    """A trial record without the divergence message (every metric in every window is kept).

    Parameters
    ----------
    r : dict
        A trial record.
    """
    m = {k: v for k, v in r["metrics"].items() if k != "reason"}
    return {"trial": r["trial"], "params": r["params"], "metrics": m}
