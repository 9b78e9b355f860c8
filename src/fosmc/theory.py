r"""Fixed-time settling bounds of the paper, eqs. (18), (30), (31), (45), (46).

- T1 (18), the sliding phase:
  2 / (2^((β1+1)/2) δ1 (1-β1)) + 2 / (2^((β2+1)/2) δ2 (β2-1)).
- T2 (30), the reaching phase:
  1 / (2^((ζ1+1)/2) δ4 (1-(ζ1+1)/2)) + 1 / (2^((ζ2+1)/2) δ5 ((ζ2+1)/2-1)).
- Ts1 = T1 + T2 (31), FoFxNTSM.
- T3 (45) = 2 / (p1 (1-ζ1)) + 2 / (p2 (ζ2-1)), with
  p_i = δ 2^((ζ+1)/2) (1 - Ξ/V3)^((ζ+1)/2); it depends on the estimation error
  Ξ through Ξ/V3, which the paper leaves free. ``xi_ratio`` sets Ξ/V3 (0 by
  default, which gives T3 = T2's form with factor 2 kept as printed).
- Ts2 (46) = T3 + the T1 terms as printed in (46), with 2^(-(β+1)/2) in the
  denominator; eq. (46) differs from (18) there, and both are reported.

Assumptions (stated by the paper, not checked here): Assumption 1 holds
with the bounds used, and Lemma 2 makes the δ6 term non-negative in V̇.

A gap in the steps (15) -> (16) and (27) -> (28): they bound the sums
Σ|εᵢ|^(β2+1) and Σ|sᵢ|^(ζ2+1) from below by ‖ε‖^(β2+1) and ‖s‖^(ζ2+1). For an
exponent p = β2 + 1 > 2 that fails when n > 1 (n = 3, εᵢ = 0.5, p = 2.9:
0.40 against 0.66); the bound that holds is the power-mean inequality
Σ|xᵢ|^p >= n^(1-p/2) ‖x‖^p (:func:`power_sum_factor`), tight at equal
components, which puts the factor n^((1-β2)/2) on δ2 and n^((1-ζ2)/2) on δ5.
:func:`corrected_settling_time_bound` gives the bounds with those factors.
"""

from __future__ import annotations

from typing import NamedTuple

from .control.fofxntsm import FoFxNTSM

__all__ = ["SettlingBound", "corrected_settling_time_bound", "power_sum_factor",
           "settling_time_bound"]  # fmt: skip


class SettlingBound(NamedTuple):
    """The bounds, s.

    Attributes
    ----------
    T1 : float
        Sliding phase, eq. (18).
    T2 : float
        Reaching phase, eq. (30).
    Ts1 : float
        T1 + T2, eq. (31): the FoFxNTSM bound.
    T3 : float
        Reaching phase of the adaptive law, eq. (45), at ``xi_ratio``.
    Ts2 : float
        T3 + ``T1_as_in_46``, eq. (46): the AFoFxNTSM bound.
    T1_as_in_46 : float
        The T1 terms as printed in eq. (46), with 2^(-(β+1)/2).
    """

    T1: float
    T2: float
    Ts1: float
    T3: float
    Ts2: float
    T1_as_in_46: float


def settling_time_bound(ctrl: FoFxNTSM, xi_ratio: float = 0.0) -> SettlingBound:
    """The settling-time bounds for the gains of ``ctrl`` (FoFxNTSM or AFoFxNTSM).

    Parameters
    ----------
    ctrl : FoFxNTSM
        Reads β1, β2, δ1, δ2 (surface) and ζ1, ζ2, δ4, δ5 (reaching law).
    xi_ratio : float
        Ξ/V3 of eq. (45), in [0, 1); 0 by default.

    Returns
    -------
    SettlingBound
        T1, T2, Ts1, T3, Ts2 and the T1 terms as printed in (46), s.

    Raises
    ------
    ValueError
        If ``xi_ratio`` is outside [0, 1).
    """
    if not 0.0 <= xi_ratio < 1.0:
        raise ValueError(f"xi_ratio must lie in [0, 1), got {xi_ratio!r}")
    b1, b2, d1, d2 = ctrl.beta1, ctrl.beta2, ctrl.delta1, ctrl.delta2
    z1, z2, d4, d5 = ctrl.zeta1, ctrl.zeta2, ctrl.delta4, ctrl.delta5
    T1 = 2 / (2 ** ((b1 + 1) / 2) * d1 * (1 - b1)) + 2 / (2 ** ((b2 + 1) / 2) * d2 * (b2 - 1))
    T2 = 1 / (2 ** ((z1 + 1) / 2) * d4 * (1 - (z1 + 1) / 2)) + 1 / (
        2 ** ((z2 + 1) / 2) * d5 * ((z2 + 1) / 2 - 1)
    )
    p1 = d4 * 2 ** ((z1 + 1) / 2) * (1 - xi_ratio) ** ((z1 + 1) / 2)
    p2 = d5 * 2 ** ((z2 + 1) / 2) * (1 - xi_ratio) ** ((z2 + 1) / 2)
    T3 = 2 / (p1 * (1 - z1)) + 2 / (p2 * (z2 - 1))
    T1_46 = 2 / (2 ** (-(b1 + 1) / 2) * d1 * (1 - b1)) + 2 / (2 ** (-(b2 + 1) / 2) * d2 * (b2 - 1))
    return SettlingBound(T1, T2, T1 + T2, T3, T3 + T1_46, T1_46)


def power_sum_factor(n: int, p: float) -> float:
    """The largest c with Σ|xᵢ|^p >= c ‖x‖^p for every x in Rⁿ: 1 for p <= 2, else n^(1-p/2).

    Parameters
    ----------
    n : int
        The dimension, >= 1.
    p : float
        The exponent, > 0.

    Returns
    -------
    float
        The factor (the power-mean inequality; equality at equal components for p > 2,
        at one non-zero component for p <= 2).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if not p > 0:
        raise ValueError(f"p must be > 0, got {p!r}")
    return 1.0 if p <= 2.0 else float(n) ** (1.0 - p / 2.0)


def corrected_settling_time_bound(ctrl: FoFxNTSM, n: int = 3,
                                  xi_ratio: float = 0.0) -> SettlingBound:  # fmt: skip
    """:func:`settling_time_bound` with the power-sum factors the steps (16) and (28) need.

    Parameters
    ----------
    ctrl : FoFxNTSM
        As for :func:`settling_time_bound`.
    n : int, default 3
        The joints (the dimension of ε and s).
    xi_ratio : float
        As for :func:`settling_time_bound`.

    Returns
    -------
    SettlingBound
        The bounds with δ2 replaced by δ2 n^((1-β2)/2) and δ5 by δ5 n^((1-ζ2)/2)
        (:func:`power_sum_factor` of β2 + 1 and ζ2 + 1); δ1 and δ4 keep theirs,
        since β1 + 1 and ζ1 + 1 are below 2.
    """
    c2 = power_sum_factor(n, ctrl.beta2 + 1.0)
    c5 = power_sum_factor(n, ctrl.zeta2 + 1.0)
    return settling_time_bound(ctrl.replace(delta2=ctrl.delta2 * c2, delta5=ctrl.delta5 * c5),
                               xi_ratio)  # fmt: skip
