"""The law's D^α ε is the derivative of the surface's memory term, for every kind offered.

Surface (9) and law (19)–(21): the law cancels δ3 D^α ε, so ṡ obeys the reaching law
only if D^α ε is exactly d/dt of the surface's δ3 D^(α-1) term. For the RL kind, the
only one offered, that is the RL integral I^(1-α) ε. The Caputo kind was removed: with
I^(1-α) ε in the surface, ṡ kept δ3 ε(0) t^-α / Γ(1-α) (from ‖ε(0)‖ = 1, ‖s‖ reached
1e-3 only at 2.6 s; from 10, never), and the consistent surface I^(1-α)[ε - ε(0)] does
not let the error go to zero (the last two tests show why).
"""

import functools
import math

import numpy as np
import pytest

import fosmc
from fosmc import Bounds, control, robots, scenarios, theory
from fosmc.control.fofxntsm import FRACTIONAL_KINDS
from fosmc.fractional import StreamingOperator

ROBOT = robots.Puma560()
DT = 5e-5  # plant step = control period
HORIZON = 0.3


@functools.cache
def _run(kind: str, m: float):
    """FoFxNTSM.paper() on the nominal plant from ε(0) = -m (1, 1, 1), as in reproduce."""
    base = scenarios.paper_case(1, HORIZON)
    qd0 = base.reference_at([0.0])[0][0]
    ctrl = control.FoFxNTSM.paper().replace(fractional_kind=kind)
    res = fosmc.simulate(ROBOT, ctrl, base.replace(q0=qd0 - m), dt=DT, control_dt=DT,
                         bounds=Bounds(q=1e3, tau=1e12))  # fmt: skip
    return ctrl, res


def test_kinds_offered():
    assert FRACTIONAL_KINDS == ("rl",)
    with pytest.raises(ValueError, match="unknown fractional_kind 'gl'"):
        control.FoFxNTSM(fractional_kind="gl")
    with pytest.raises(ValueError, match="stalls at a fraction of ε"):
        control.AFoFxNTSM.paper().replace(fractional_kind="caputo")


@pytest.mark.parametrize("m", [1.0, 10.0])
@pytest.mark.parametrize("kind", FRACTIONAL_KINDS)
def test_reaches_surface_within_T2(kind, m):
    ctrl, res = _run(kind, m)
    T2 = theory.settling_time_bound(ctrl).T2  # eq. (30), 0.108 s
    ns = np.linalg.norm(res.s, axis=1)
    below = np.nonzero(ns < 1e-3)[0]
    assert below.size, f"{kind}, m = {m}: ‖s‖ never below 1e-3 (final {ns[-1]:.3g})"
    t_reach = res.time[below[0]]
    assert t_reach <= T2, (kind, m, t_reach, T2)


@pytest.mark.parametrize("m", [1.0, 10.0])
@pytest.mark.parametrize("kind", FRACTIONAL_KINDS)
def test_sdot_is_the_reaching_law(kind, m):
    """Along the closed loop, ṡ + δ4 sig^ζ1(s) + δ5 sig^ζ2(s) + δ6 D^α1 sign(s) ≈ 0.

    With the exact nominal model the law leaves exactly the reaching law (21) in ṡ,
    up to the zero-order hold; any memory term of the surface that the law's D^α ε
    does not cancel stays in the residual. An inconsistent Caputo surface,
    I^(1-α) ε, would leave δ3 ε(0) t^-α / Γ(1-α) there: 2.2 m to 3.5 m rad/s² on
    the window below (measured before the fix: 3.5 and 35 at m = 1 and 10), 50
    times the tolerance. The window starts after the reaching phase and ends
    before ε crosses zero, where K(ε) ε̇ is steep and the zero-order hold shows.
    """
    ctrl, res = _run(kind, m)
    s = res.s
    sg = np.sign(s)
    d_sign = StreamingOperator(ctrl.alpha1, DT, kind=kind, horizon=HORIZON, channels=3)
    d_sign = d_sign.run(sg)  # the law's D^α1 sign(s), fed the same samples
    reach = (ctrl.delta4 * np.abs(s) ** ctrl.zeta1 + ctrl.delta5 * np.abs(s) ** ctrl.zeta2) * sg
    resid = np.diff(s, axis=0) / DT + (reach + ctrl.delta6 * d_sign)[:-1]
    window = (res.time[:-1] >= 0.15) & (res.time[:-1] <= 0.25)
    worst = np.abs(resid[window]).max()
    # the inconsistent Caputo surface's leftover, at its smallest on the window
    leftover = ctrl.delta3 * m * 0.25**-ctrl.alpha / math.gamma(1 - ctrl.alpha)
    # measured: 0.010, 0.050 (rl, m = 1, 10), 0.008, 0.032 (caputo); leftover 2.2 m
    assert worst < 0.02 * leftover, (kind, m, worst, leftover)


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_the_consistent_caputo_memory_does_not_vanish_with_the_error(alpha):
    """Why Caputo was removed: I^(1-α)[x - x(0)] -> -x(0) t^(1-α) / Γ(2-α) as x -> 0.

    So a surface with that memory term, the only one whose derivative is the Caputo
    D^α ε of the law, cannot have s = 0 and ε -> 0 together.
    """
    h, n = 1e-3, 20_000
    t = np.arange(n) * h
    x = 0.8 * np.exp(-t / 0.05)  # an error that decays to zero
    shifted = StreamingOperator(alpha - 1, h, horizon=n * h).run(x - x[0])
    plain = StreamingOperator(alpha - 1, h, horizon=n * h).run(x)
    limit = -x[0] * t ** (1 - alpha) / math.gamma(2 - alpha)
    late = t > 10.0
    np.testing.assert_allclose(shifted[late] - plain[late], limit[late], rtol=1e-6)
    assert np.all(np.abs(shifted[late]) > 0.9 * np.abs(limit[late]))  # it grows, not vanishes
    assert np.all(np.abs(plain[late]) < 0.01 * np.abs(limit[late]))  # the RL one vanishes


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_caputo_derivative_is_derivative_of_the_shifted_integral(alpha):
    """d/dt I^(1-α)[x - x(0)] = Caputo D^α x, discretely, for x(0) != 0 (operators)."""
    h, n = 1e-4, 3000
    t = np.arange(n) * h
    x = 2.0 + np.sin(7 * t) + t**2
    integral = StreamingOperator(alpha - 1, h, horizon=n * h).run(x - x[0])
    caputo = StreamingOperator(alpha, h, kind="caputo", horizon=n * h).run(x)
    rl = StreamingOperator(alpha, h, kind="rl", horizon=n * h).run(x)
    ds = np.diff(integral) / h  # over [t_k, t_k+1]
    mid = 0.5 * (caputo[1:] + caputo[:-1])
    late = t[1:] > 0.05
    assert np.max(np.abs(ds - mid)[late]) < 1e-3 * np.max(np.abs(caputo))
    # the unshifted integral differs by the RL term x(0) t^-α / Γ(1-α)
    ds_rl = np.diff(StreamingOperator(alpha - 1, h, horizon=n * h).run(x)) / h
    assert np.max(np.abs(ds_rl - 0.5 * (rl[1:] + rl[:-1]))[late]) < 1e-3 * np.max(np.abs(rl))
    assert np.min(np.abs(ds_rl - ds)[late]) > 0.5 * x[0] * 0.3**-alpha / math.gamma(1 - alpha)
