"""The ideal sliding motion (12) of surface (9): solver, fixed-time study, the proof's gap."""

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from fosmc import control, robots, scenarios, simulate, theory
from fosmc.ideal_sliding import (
    ORDER,
    first_crossing,
    fixed_time_study,
    rl_integral,
    settling_time,
    solve_ideal_sliding,
    t1_bound,
)

# Section 5.1: δ1 = δ2 = δ3 = 6, β1 = 0.8, β2 = 1.9, α = 0.9.
D1, D2, D3, B1, B2, ALPHA = 6.0, 6.0, 6.0, 0.8, 1.9, 0.9
PAPER = dict(delta1=D1, delta2=D2, delta3=D3, beta1=B1, beta2=B2, alpha=ALPHA)


def ideal(eps0, horizon, h, **changes):
    return solve_ideal_sliding(eps0, **{**PAPER, **changes}, horizon=horizon, h=h)


def mittag_leffler(a, z):
    """E_a(-z) for z ≥ 0 by its power series Σ (-z)^k / Γ(a k + 1) (fine for z ≲ 30)."""
    if z == 0.0:
        return 1.0
    terms, k = [], 0
    while True:
        log_term = k * math.log(z) - math.lgamma(a * k + 1)
        terms.append((-1) ** k * math.exp(log_term))
        if k > 5 and log_term < -40:
            return math.fsum(terms)
        k += 1


def ablation_time(lo, hi):
    """∫_lo^hi dε / (δ1 ε^β1 + δ2 ε^β2): time of ε̇ = -δ1 sig^β1 - δ2 sig^β2 from hi to lo.

    Split into decades, as quad alone misses much of the integrable singularity at 0.
    """
    f = lambda e: 1.0 / (D1 * e**B1 + D2 * e**B2)  # noqa: E731
    if math.isinf(hi):
        return ablation_time(lo, 1e3) + quad(f, 1e3, math.inf)[0]
    edges = [x for x in hi * 10.0 ** -np.arange(13.0) if x > lo] + [lo]
    return sum(quad(f, b, a)[0] for a, b in itertools.pairwise(edges))


# --- analytic case -------------------------------------------------------------------------
@pytest.mark.parametrize(("alpha", "delta3"), [(0.9, 6.0), (0.5, 3.0), (0.3, 2.0)])
def test_linear_memory_case_is_a_mittag_leffler_function(alpha, delta3):
    # δ1 = δ2 = 0: sE - ε0 = -δ3 s^(α-1) E, so ε = ε0 E_(2-α)(-δ3 t^(2-α)).
    eps0 = 0.5
    r = ideal(eps0, 2.0, 1e-3, delta1=0.0, delta2=0.0, delta3=delta3, alpha=alpha)
    exact = eps0 * np.array([mittag_leffler(2 - alpha, delta3 * t ** (2 - alpha)) for t in r.t])
    assert np.max(np.abs(r.eps - exact)) < 2e-6 * eps0
    assert np.min(exact) < -0.01 * eps0  # the exact solution itself overshoots below 0


def test_the_series_is_right_where_it_is_known():
    # E_1(-z) = exp(-z), E_2(-z²) = cos z.
    assert mittag_leffler(1.0, 3.0) == pytest.approx(math.exp(-3.0), rel=1e-12)
    assert mittag_leffler(2.0, 4.0) == pytest.approx(math.cos(2.0), abs=1e-12)


# --- order of convergence ------------------------------------------------------------------
def slope(hs, errs):
    return np.polyfit(np.log(hs), np.log(errs), 1)[0]


def test_order_on_the_analytic_case():
    hs = [1 / 50, 1 / 100, 1 / 200, 1 / 400]
    exact = mittag_leffler(2 - ALPHA, D3 * 1.0 ** (2 - ALPHA))
    errs = [abs(ideal(1.0, 1.0, h, delta1=0.0, delta2=0.0).eps[-1] - exact) for h in hs]
    assert slope(hs, errs) == pytest.approx(ORDER, abs=0.15)


@pytest.mark.parametrize(("eps0", "t_check"), [(1.0, 0.2), (1.0, 1.0), (10.0, 0.05)])
def test_order_on_the_nonlinear_case(eps0, t_check):
    # Against a run at h/16 of the finest; t = 1 s lies after the zero crossing (0.28 s).
    ref_h = 1 / 6400
    ref = ideal(eps0, 1.0, ref_h).eps[round(t_check / ref_h)]
    hs = [1 / 100, 1 / 200, 1 / 400]
    errs = [abs(ideal(eps0, 1.0, h).eps[round(t_check / h)] - ref) for h in hs]
    assert slope(hs, errs) == pytest.approx(ORDER, abs=0.15)


def test_rate_is_the_derivative_of_the_solution():
    # ε̇ from (12) at the computed memory against the centred difference of ε.
    h = 1e-3
    r = ideal(1.0, 2.0, h)
    fd = np.gradient(r.eps, h)
    inner = slice(50, None)  # away from t = 0, where ε̈ ~ t^(-α) is unbounded
    assert np.max(np.abs(fd[inner] - r.rate[inner])) < 1e-3 * np.max(np.abs(r.rate))


def test_solution_is_odd_in_the_initial_error():
    a, b = ideal(0.7, 1.0, 1e-3), ideal(-0.7, 1.0, 1e-3)
    np.testing.assert_array_equal(a.eps, -b.eps)


# --- the fractional integral ---------------------------------------------------------------
@pytest.mark.parametrize("order", [0.1, 0.5, 1.1])
def test_rl_integral_is_exact_on_lines_and_second_order_on_parabolas(order):
    t = np.linspace(0.0, 1.0, 201)
    lin = rl_integral(2.0 + 3.0 * t, 0.005, order)
    exact = 2.0 * t**order / math.gamma(order + 1) + 3.0 * t ** (order + 1) / math.gamma(order + 2)
    np.testing.assert_allclose(lin, exact, rtol=1e-12, atol=1e-14)
    errs = []
    for n in (50, 100, 200):
        tt = np.linspace(0.0, 1.0, n + 1)
        approx = rl_integral(tt**2, 1.0 / n, order)[-1]
        errs.append(abs(approx - 2.0 / math.gamma(order + 3)))
    assert slope([1 / 50, 1 / 100, 1 / 200], errs) == pytest.approx(2.0, abs=0.15)


def test_memory_of_the_solution_is_the_fractional_integral_of_its_error():
    r = ideal(1.0, 1.0, 1e-3)
    np.testing.assert_allclose(r.memory, rl_integral(r.eps, 1e-3, 1 - ALPHA), atol=1e-14)


# --- ablation δ3 = 0: a memoryless ODE, truly fixed-time -----------------------------------
def test_t1_is_eq_18_and_the_projects_bound():
    b = theory.settling_time_bound(control.FoFxNTSM.paper())
    assert t1_bound(D1, D2, B1, B2) == pytest.approx(b.T1, rel=1e-14)
    assert t1_bound(D1, D2, B1, B2) == pytest.approx(
        2 / (2**0.9 * 6 * 0.2) + 2 / (2**1.45 * 6 * 0.9), rel=1e-14
    )


@pytest.mark.parametrize("eps0", [1e-3, 1e-2, 1e-1, 1.0, 10.0])
def test_ablation_settles_as_the_quadrature_says_and_within_t1(eps0):
    r = ideal(eps0, 1.0, 2e-4, delta3=0.0)
    assert np.min(r.eps) > -1e-15  # no crossing: ε = 0 is invariant without memory
    assert np.all(np.diff(np.abs(r.eps)) <= 0.0)  # V1 never increases: (16) holds
    for theta in (1e-6, 1e-9):
        assert settling_time(r.t, r.eps, theta) == pytest.approx(
            ablation_time(theta, eps0), rel=1e-4
        )
    assert ablation_time(0.0, eps0) < t1_bound(D1, D2, B1, B2)


def test_ablation_is_fixed_time_with_a_supremum_below_t1():
    sup = ablation_time(0.0, math.inf)
    assert ablation_time(0.0, 1e4) < sup < t1_bound(D1, D2, B1, B2)
    # ∫_0^1 < ∫_0^1 dε / (δ1 ε^β1) and ∫_1^∞ < ∫_1^∞ dε / (δ2 ε^β2)
    assert sup < 1 / (D1 * (1 - B1)) + 1 / (D2 * (B2 - 1))


# --- the gap in the proof: ε = 0 is not invariant, V̇1 > 0 ----------------------------------
def test_zero_is_crossed_with_nonzero_speed_and_v1_increases():
    h = 1e-3
    r = ideal(1.0, 1.0, h)
    tc = first_crossing(r.t, r.eps)
    assert 0.0 < tc < 1.0
    k = int(tc / h)  # ε_k > 0 ≥ ε_(k+1)
    # at the crossing ε̇ = -δ3 I^(1-α) ε: the memory of the positive past pushes ε below 0
    w = (tc - r.t[k]) / h
    mem_c = (1 - w) * r.memory[k] + w * r.memory[k + 1]
    rate_c = (1 - w) * r.rate[k] + w * r.rate[k + 1]
    assert mem_c > 0.01
    assert rate_c == pytest.approx(-D3 * mem_c, rel=1e-2)
    vdot = r.eps * r.rate
    assert np.max(vdot) > 1e-5
    assert np.max(np.diff(r.eps**2)) > 1e-8  # V1 itself grows between samples
    # (16) V̇1 ≤ -δ1|ε|^(β1+1) - δ2|ε|^(β2+1) fails where the dropped term ε I^(1-α)ε < 0
    bound16 = -D1 * np.abs(r.eps) ** (B1 + 1) - D2 * np.abs(r.eps) ** (B2 + 1)
    assert np.any(vdot > bound16 + 1e-6)
    # not a numerical artefact: the same at h / 2
    r2 = ideal(1.0, 1.0, h / 2)
    assert np.max(r2.eps * r2.rate) == pytest.approx(np.max(vdot), rel=1e-2)
    assert first_crossing(r2.t, r2.eps) == pytest.approx(tc, rel=1e-3)
    assert np.min(r2.eps) == pytest.approx(np.min(r.eps), rel=1e-3)
    assert np.min(r.eps) < -1e-3


def test_tail_is_slaved_to_a_slowly_decaying_memory():
    # After the crossing δ1|ε|^β1 ≈ δ3|I^(1-α)ε| and I^(1-α)ε ∝ t^(-α), so |ε| ∝ t^(-α/β1).
    h = 4e-3
    r = ideal(1.0, 40.0, h)
    late = r.t >= 5.0
    slaved = -((D3 * np.abs(r.memory[late]) / D1) ** (1 / B1))
    np.testing.assert_allclose(r.eps[late], slaved, rtol=0.02)
    ks = [round(t / h) for t in (10.0, 20.0, 40.0)]
    tail_slope = np.polyfit(np.log(r.t[ks]), np.log(np.abs(r.eps[ks])), 1)[0]
    assert tail_slope == pytest.approx(-ALPHA / B1, abs=0.03)
    mem_slope = np.polyfit(np.log(r.t[ks]), np.log(np.abs(r.memory[ks])), 1)[0]
    assert mem_slope == pytest.approx(-ALPHA, abs=0.03)
    # settling to θ takes ∝ θ^(-β1/α): a tenth of the threshold costs about 10^0.89 = 7.7 times
    ratio = settling_time(r.t, r.eps, 1e-4) / settling_time(r.t, r.eps, 1e-3)
    assert ratio == pytest.approx(10 ** (B1 / ALPHA), rel=0.1)


# --- the fixed-time study ------------------------------------------------------------------
def test_fixed_time_study_contradicts_eq_18_and_is_converged_in_h():
    rows = fixed_time_study()
    finer = fixed_time_study(h=5e-4)
    t1 = t1_bound(D1, D2, B1, B2)
    for a, b in zip(rows, finer):
        for key in ("t_paper", "t_ablation", "t_cross"):
            x, y = getattr(a, key), getattr(b, key)
            assert abs(x - y) <= 0.02 * abs(y)
        assert a.T1 == t1
        assert a.t_ablation < t1
        assert a.t_ablation == pytest.approx(ablation_time(1e-3, a.magnitude), rel=1e-3, abs=1e-9)
        assert a.vdot_max > 0.0 and a.undershoot < 0.0
    by_m = {r.magnitude: r for r in rows}
    assert by_m[1e-3].t_paper == 0.0  # ε(0) is the threshold itself
    assert by_m[1.0].t_paper > t1 and by_m[10.0].t_paper > 3 * by_m[1.0].t_paper
    assert by_m[1e-2].t_paper < by_m[1e-1].t_paper < by_m[1.0].t_paper


# --- cross-check with the closed loop of fosmc.sim -----------------------------------------
@pytest.mark.parametrize(("m", "horizon"), [(0.01, 0.8), (1.0, 2.0)])
def test_closed_loop_settles_like_the_ideal_sliding_motion(m, horizon):
    ctrl = control.FoFxNTSM.paper()
    base = scenarios.paper_case(1, horizon)
    qd0 = base.reference_at([0.0])[0][0]
    res = simulate(robots.Puma560(), ctrl, base.replace(q0=qd0 - m), dt=1e-5, control_dt=1e-5)
    # Joint 1: q̇_d,1(0) = 0, so ε̇(0) = 0 as for a start at rest (joints 2 and 3 start
    # with ε̇(0) = π/5, which changes their reaching phase). Every 1e-3 s.
    step, h = 100, 1e-3
    t = res.time[::step]
    e = res.error[::step, 0]
    de = res.qd[::step, 0] - base.reference_at(t)[1][:, 0]
    # The simulator's s is surface (9), recomputed with the full-memory integral:
    s = de + D1 * np.sign(e) * np.abs(e) ** B1 + D2 * np.sign(e) * np.abs(e) ** B2
    s += D3 * rl_integral(e, h, 1 - ctrl.alpha)
    s_sim = res.s[::step, 0]
    assert np.max(np.abs(s - s_sim)) < 1e-4 * np.max(np.abs(s_sim))
    r = ideal(-m, horizon, h)
    # Settling to 1e-3 rad: on the manifold from t = 0 the ideal error moves at once with
    # ε̇ = -δ1 sig^β1 - δ2 sig^β2, while the arm starts with ε̇ = 0 and needs a reaching
    # phase (s < 1e-3 after 0.03 s at m = 0.01, 0.07 s at m = 1) to get there. The lag adds
    # area under ε, hence memory, hence a slightly larger slaved tail (about +10 % at
    # m = 1, +20 % at m = 0.01) and a later settling: 6-8 % measured; 15 % leaves margin
    # without hiding a difference of kind (a memory-free tail would settle at 0.54 s).
    t_sim = settling_time(t, e, 1e-3)
    t_ideal = settling_time(r.t, r.eps, 1e-3)
    assert t_sim == pytest.approx(t_ideal, rel=0.15)
    # After 0.5 s both tails are the same power law up to that constant factor.
    tail = t >= 0.5
    ratio = e[tail] / r.eps[tail]
    assert np.max(ratio) / np.min(ratio) < 1.03
    assert 1.0 < np.min(ratio) and np.max(ratio) < 1.3


# --- input validation and the helpers ------------------------------------------------------
@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"beta1": 1.0}, r"beta1 must lie in \(0, 1\)"),
        ({"beta2": 1.0}, r"beta2 must lie in \(1, inf\)"),
        ({"alpha": 0.0}, r"alpha must lie in \(0, 1\)"),
        ({"delta3": -1.0}, r"delta3 must lie in \[0, inf\)"),
        ({"eps0": math.nan}, r"eps0 must lie in"),
        ({"h": 0.0}, r"h must lie in \(0, inf\)"),
        ({"horizon": 1.0, "h": 0.3}, r"horizon must be a positive integer multiple of h"),
    ],
)
def test_invalid_inputs_are_rejected(changes, match):
    args = {"eps0": 1.0, **PAPER, "horizon": 1.0, "h": 1e-2, **changes}
    with pytest.raises(ValueError, match=match):
        solve_ideal_sliding(**args)


def test_settling_time_and_crossing_conventions():
    t = np.arange(5.0)
    assert settling_time(t, [0.1, 0.2, 0.0, 0.1, 0.0], 0.5) == 0.0
    assert settling_time(t, [1.0, 0.0, 0.0, 0.0, 0.6], 0.5) == math.inf
    assert settling_time(t, [1.0, -1.0, 0.0, 0.0, 0.0], 0.5) == pytest.approx(1.5)
    assert first_crossing(t, [1.0, 1.0, 1.0, 1.0, 1.0]) == math.inf
    assert first_crossing(t, [-2.0, -1.0, 1.0, 1.0, 1.0]) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="strictly increasing"):
        settling_time([0.0, 0.0], [1.0, 1.0], 0.5)
    with pytest.raises(ValueError, match=r"threshold must lie in \(0, inf\)"):
        settling_time(t, t, 0.0)
    with pytest.raises(ValueError, match="magnitudes must not be empty"):
        fixed_time_study(())
    with pytest.raises(ValueError, match=r"magnitude must lie in \(0, inf\)"):
        fixed_time_study((-1.0,))
