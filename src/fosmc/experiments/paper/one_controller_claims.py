"""The paper's claims about one controller: no drift, the choice of α, fixed-time convergence.

Each function turns measured values into a :class:`fosmc.experiments.paper.verdicts.Verdict`
with its robustness: the same rule applied to the runs of each other setting.
"""

from __future__ import annotations

import math

import numpy as np

from ... import theory
from . import verdicts as vd

__all__ = ["alpha_verdict", "drift_verdict", "error_fixed_time_verdict", "proof_gap",
           "reaching_verdict"]  # fmt: skip

DRIFT = 0.05  # growth of l̂ over the second half, relative to its final value
REACH = 1e-2  # rad: "reaches the trajectory" = max |ε| over the second half below this


def _drift_rule(m: dict | None) -> tuple[str, str]:
    if not m or m.get("status") != "ok":
        return vd.NOT, "diverged"
    g = m["l_hat_growth"]
    return (vd.REPRODUCED if g <= DRIFT else vd.NOT), f"second-half growth {100 * g:.2g} %"


def drift_verdict(base: dict, rerun: dict, name: str, adapt: dict) -> vd.Verdict:
    """ "No drift of the adaptive estimates" (Figures 11 and 12), with what the adaptation did.

    Parameters
    ----------
    base : dict
        Run name -> metrics in the base setting.
    rerun : dict
        Setting -> (run name -> metrics).
    name : str
        The AFoFxNTSM.paper() run.
    adapt : dict
        :func:`fosmc.experiments.paper.adaptation.adaptation_report` of the base run.

    Returns
    -------
    Verdict
        The verdict, with its robustness over the settings of ``rerun``.
    """
    verdict, text = _drift_rule(base[name])
    lh = ", ".join(f"{x:.3g}" for x in base[name].get("l_hat_final", []))
    measured = (
        f"final l̂ = {lh}; {text}. But the adaptation runs only while ‖s‖ > ω: "
        f"{adapt['time_outside']:.3g} s in all, the last at {adapt['last_outside']:.3g} s; "
        f"the final estimate l̂1 + l̂2‖q‖ + l̂3‖q̇‖² = {adapt['estimate_final']:.3g} rad/s² "
        f"against the ‖M⁻¹(τ_f + τ_d)‖ it should bound, mean {adapt['bound_mean']:.3g}, "
        f"max {adapt['bound_max']:.3g} rad/s² (covered at {100 * adapt['coverage']:.2g} % of "
        "the run): no drift holds because the estimates stop, not because they converged"
    )
    v = vd.Verdict(
        "no_drift_case2",
        "Case 2: no drift of the adaptive estimates (Figures 11-12)",
        f"growth of l̂ over the second half <= {DRIFT:.0%} of its final value",
        measured,
        verdict,
        values={"growth": base[name].get("l_hat_growth"), **adapt},
    )
    for setting, sums in rerun.items():
        vv, tt = _drift_rule(sums.get(name))
        v.robustness.append({"setting": setting.label, "verdict": vv, "measured": tt})
    return v


def _alpha_rule(sums: dict, names: dict[float, str], window: str) -> tuple[str, str, dict]:
    key = f"rms_{window}"
    ok = {a: sums[n].get("status") == "ok" for a, n in names.items()}
    vals = {a: sums[n][key] if ok[a] else math.inf for a, n in names.items()}
    reach = {
        a: sums[n].get("status") == "ok" and sums[n]["max_err_second_half"] < REACH
        for a, n in names.items()
    }
    best = min(vals, key=vals.get)
    others = [a for a in names if a != 0.9]
    others_track = all(reach[a] for a in others)
    if best == 0.9 and not others_track:
        v = vd.REPRODUCED
    elif best == 0.9:
        v = vd.PARTLY
    else:
        v = vd.NOT
    text = "; ".join(f"α = {a:g}: {x:.4g}" for a, x in vals.items())
    text += " rad; " + ", ".join(f"α = {a:g} reaches it: {reach[a]}" for a in others)
    return v, text, {"rms": vals, "reach": reach}


def alpha_verdict(base: dict, rerun: dict, names: dict[float, str]) -> vd.Verdict:
    """Figure 2: "α = 0.9 tracks best; α = 0.1 and 0.5 do not reach the trajectory".

    Parameters
    ----------
    base : dict
        Run name -> metrics in the base setting.
    rerun : dict
        Setting -> (run name -> metrics).
    names : dict
        α -> run name.

    Returns
    -------
    Verdict
        The verdict, with its robustness over the settings of ``rerun``.
    """
    v, text, vals = _alpha_rule(base, names, "whole")
    out = vd.Verdict(
        "alpha",
        "Figure 2: α = 0.9 tracks best; α = 0.1 and 0.5 do not reach the trajectory",
        "α = 0.9 has the least mean RMS (whole run); reproduced if α = 0.1 and 0.5 do not "
        f"reach the trajectory (max |ε| over the second half >= {REACH:g} rad), partly if "
        "they do",
        text,
        v,
        values=vals,
    )
    for setting, sums in rerun.items():
        vv, tt, _ = _alpha_rule(sums, names, "whole")
        out.robustness.append({"setting": setting.label, "verdict": vv, "measured": tt})
    vv, tt, _ = _alpha_rule(base, names, "steady")
    out.robustness.append({"setting": "RMS over the steady window", "verdict": vv, "measured": tt})
    return out


def _reach_rule(rows: list[dict], ts1: float) -> tuple[str, str]:
    ts = [r["t_s"] for r in rows]
    ok = all(math.isfinite(x) for x in ts) and max(ts) <= ts1
    return (vd.REPRODUCED if ok else vd.NOT), f"{min(ts):.3g}-{max(ts):.3g} s"


def reaching_verdict(sweeps: dict[str, list[dict]], bounds) -> vd.Verdict:
    """Theorem 1, reaching: ‖s‖ reaches 0 before Ts1 of eq. (31) whatever ε(0).

    Parameters
    ----------
    sweeps : dict
        Variant label -> rows ``{"m", "t_s", "t_e", "peak_tau"}``; the first is the base.
    bounds : SettlingBound
        :func:`fosmc.theory.settling_time_bound` of FoFxNTSM.paper().

    Returns
    -------
    Verdict
        The verdict, with its robustness over the variants of ``sweeps``.
    """
    labels = list(sweeps)
    rows = sweeps[labels[0]]
    m = [r["m"] for r in rows]
    verdict, text = _reach_rule(rows, bounds.Ts1)
    v = vd.Verdict(
        "fixed_time_reaching",
        "Theorem 1: fixed-time reaching, ‖s‖ reaches 0 before the bound whatever ε(0)",
        f"reaching time of ‖s‖ below the threshold <= Ts1 for |ε(0)| from {min(m):g} to "
        f"{max(m):g} rad",
        f"{text}; T2 = {bounds.T2:.3g} s, Ts1 = {bounds.Ts1:.3g} s",
        verdict,
        values={"t_s": [r["t_s"] for r in rows], "T2": bounds.T2, "Ts1": bounds.Ts1},
    )
    for label in labels[1:]:
        vv, tt = _reach_rule(sweeps[label], bounds.Ts1)
        v.robustness.append({"setting": label, "verdict": vv, "measured": tt})
    return v


def _error_rule(ts: list[float], ts1: float) -> tuple[str, str]:
    finite = [x for x in ts if math.isfinite(x)]
    ok = len(finite) == len(ts) and max(ts) <= ts1
    text = (f"{min(finite):.3g}-{max(finite):.3g} s" if finite else "never") + (
        "" if len(finite) == len(ts) else f"; not within the horizon for {len(ts) - len(finite)}"
    )
    return (vd.REPRODUCED if ok else vd.NOT), text


def proof_gap(ctrl, n: int = 3) -> dict:
    """The power-sum step of (15) -> (16) and (27) -> (28), measured for ``ctrl``'s exponents.

    Parameters
    ----------
    ctrl : FoFxNTSM
        Reads β2 and ζ2 (and the gains of the bounds).
    n : int, default 3
        The joints.

    Returns
    -------
    dict
        ``sum`` and ``norm``: Σ|εᵢ|^(β2+1) and ‖ε‖^(β2+1) at εᵢ = 0.5 (the step takes
        the second as a lower bound of the first); ``factor_delta2`` and
        ``factor_delta5``: n^((1-β2)/2) and n^((1-ζ2)/2)
        (:func:`fosmc.theory.power_sum_factor`); ``Ts1``: Ts1 with them
        (:func:`fosmc.theory.corrected_settling_time_bound`).
    """
    p = ctrl.beta2 + 1.0
    eps = np.full(n, 0.5)
    return {
        "n": n,
        "sum": float(np.sum(np.abs(eps) ** p)),
        "norm": float(np.linalg.norm(eps) ** p),
        "factor_delta2": theory.power_sum_factor(n, p),
        "factor_delta5": theory.power_sum_factor(n, ctrl.zeta2 + 1.0),
        "Ts1": theory.corrected_settling_time_bound(ctrl, n).Ts1,
    }


def error_fixed_time_verdict(sweeps: dict[str, list[dict]], ideal: list, bounds,
                             gap: dict | None = None) -> vd.Verdict:  # fmt: skip
    """Theorem 1, sliding phase: ε settles before Ts1 whatever ε(0); the ideal motion beside it.

    Parameters
    ----------
    sweeps : dict
        As for :func:`reaching_verdict`.
    ideal : list of FixedTimeRow
        :func:`fosmc.ideal_sliding.fixed_time_study` at the same magnitudes.
    bounds : SettlingBound
        The bounds of FoFxNTSM.paper().
    gap : dict, optional
        :func:`proof_gap` of FoFxNTSM.paper(): said in the measured text and kept
        in the values as ``proof_gap``.

    Returns
    -------
    Verdict
        The verdict, with its robustness over the variants of ``sweeps``.
    """
    labels = list(sweeps)
    rows = sweeps[labels[0]]
    verdict, text = _error_rule([r["t_e"] for r in rows], bounds.Ts1)
    abl = ", ".join(f"{r.t_ablation:.3g}" for r in ideal)
    v = vd.Verdict(
        "fixed_time_error",
        "Theorem 1: fixed-time convergence of the tracking error, ε settles before Ts1 "
        "whatever ε(0)",
        f"settling time of ‖ε‖ below the threshold <= Ts1 = {bounds.Ts1:.3g} s for every |ε(0)|",
        f"{text}. With δ3 = 0 the ideal motion settles in {abl} s (T1 = {ideal[0].T1:.3g} s): "
        "the fractional memory term of surface (9) is what makes the settling time grow with "
        "ε(0); the step (15) -> (16) of the proof drops -δ3 εᵀ D^(α-1) ε, which is not "
        "sign-definite (fosmc.ideal_sliding)" + ("" if gap is None else _gap_text(gap)),
        verdict,
        values={
            "t_e": [r["t_e"] for r in rows],
            "ideal": [r.t_paper for r in ideal],
            "ideal_delta3_0": [r.t_ablation for r in ideal],
            "T1": ideal[0].T1,
            "Ts1": bounds.Ts1,
            **({} if gap is None else {"proof_gap": gap}),
        },
    )
    for label in labels[1:]:
        vv, tt = _error_rule([r["t_e"] for r in sweeps[label]], bounds.Ts1)
        v.robustness.append({"setting": label, "verdict": vv, "measured": tt})
    vv, tt = _error_rule([r.t_paper for r in ideal], bounds.Ts1)
    v.robustness.append(
        {
            "setting": "ideal sliding motion s ≡ 0, eq. (12), independent full-memory solver",
            "verdict": vv,
            "measured": tt,
        }
    )
    return v


def _gap_text(gap: dict) -> str:
    return (f"; it also bounds Σ|εᵢ|^(β2+1) below by ‖ε‖^(β2+1), which fails for n = "
            f"{gap['n']} (at εᵢ = 0.5: {gap['sum']:.2g} against {gap['norm']:.2g}): the "
            f"power-mean inequality puts n^((1-β2)/2) = {gap['factor_delta2']:.2g} on δ2, "
            f"and (27) -> (28) n^((1-ζ2)/2) = {gap['factor_delta5']:.2g} on δ5, so that "
            f"Ts1 = {gap['Ts1']:.3g} s (fosmc.theory.corrected_settling_time_bound)")  # fmt: skip


def finite_or_none(x: float) -> float | None:
    """``x`` if finite, else None (for JSON).

    Parameters
    ----------
    x : float
        A value.
    """
    return float(x) if np.isfinite(x) else None
