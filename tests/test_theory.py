"""Settling-time bounds of eqs. (18), (30), (31), (45), (46)."""

import pytest

from fosmc import control, theory


def test_bounds_match_the_equations_at_the_paper_gains():
    # δ1 = δ2 = 6, β1 = 0.8, β2 = 1.9, δ4 = δ5 = 50, ζ1 = 0.7, ζ2 = 1.5 (Section 5)
    t1 = 2 / (2**0.9 * 6 * 0.2) + 2 / (2**1.45 * 6 * 0.9)  # (18)
    t2 = 1 / (2**0.85 * 50 * 0.15) + 1 / (2**1.25 * 50 * 0.25)  # (30)
    t1_46 = 2 / (2**-0.9 * 6 * 0.2) + 2 / (2**-1.45 * 6 * 0.9)  # (46), as printed
    b = theory.settling_time_bound(control.AFoFxNTSM.paper())
    assert b.T1 == pytest.approx(t1, rel=1e-12)
    assert b.T2 == pytest.approx(t2, rel=1e-12)
    assert b.Ts1 == pytest.approx(t1 + t2, rel=1e-12)
    assert b.T3 == pytest.approx(t2, rel=1e-12)  # Ξ/V3 = 0: (45) reduces to (30)
    assert b.Ts2 == pytest.approx(t2 + t1_46, rel=1e-12)


def test_bounds_shrink_as_the_gains_grow_and_grow_with_the_estimation_error():
    c = control.FoFxNTSM.paper()
    base = theory.settling_time_bound(c)
    faster = theory.settling_time_bound(c.replace(delta1=12.0, delta4=100.0))
    assert faster.T1 < base.T1 and faster.T2 < base.T2
    assert theory.settling_time_bound(c, xi_ratio=0.5).T3 > base.T3
    with pytest.raises(ValueError, match=r"xi_ratio must lie in \[0, 1\)"):
        theory.settling_time_bound(c, xi_ratio=1.0)


def test_the_power_sum_bound_of_steps_16_and_28_needs_the_factor():
    import numpy as np
    from hypothesis import given, settings
    from hypothesis import strategies as hs

    # Issue 24's counterexample: n = 3, every component 0.5, p = beta2 + 1 = 2.9
    x = np.full(3, 0.5)
    assert np.sum(np.abs(x) ** 2.9) == pytest.approx(0.402, abs=1e-3)
    assert np.linalg.norm(x) ** 2.9 == pytest.approx(0.659, abs=1e-3)  # the bound (16) uses
    c = theory.power_sum_factor(3, 2.9)
    assert c == pytest.approx(3 ** ((1 - 1.9) / 2))
    # tight at equal components, and holds everywhere
    assert np.sum(np.abs(x) ** 2.9) == pytest.approx(c * np.linalg.norm(x) ** 2.9, rel=1e-12)

    @settings(max_examples=300, deadline=None)
    @given(hs.lists(hs.floats(-10, 10), min_size=1, max_size=6), hs.floats(0.2, 5.0))
    def holds(v, p):
        v = np.array(v)
        lhs = np.sum(np.abs(v) ** p)
        rhs = theory.power_sum_factor(v.size, p) * np.linalg.norm(v) ** p
        assert lhs >= rhs * (1 - 1e-12) - 1e-300

    holds()
    assert theory.power_sum_factor(3, 1.8) == 1.0  # beta1 + 1 < 2: (16)'s delta1 term holds
    with pytest.raises(ValueError):
        theory.power_sum_factor(0, 2.5)


def test_the_corrected_bounds_put_the_factors_on_delta2_and_delta5():
    c = control.FoFxNTSM.paper()
    b = theory.settling_time_bound(c)
    k = theory.corrected_settling_time_bound(c)
    f2, f5 = 3 ** ((1 - c.beta2) / 2), 3 ** ((1 - c.zeta2) / 2)
    # the beta2 and zeta2 terms of (18) and (30) grow by 1/f; the others are unchanged
    t1_b2 = 2 / (2 ** ((c.beta2 + 1) / 2) * c.delta2 * (c.beta2 - 1))
    t2_z2 = 1 / (2 ** ((c.zeta2 + 1) / 2) * c.delta5 * ((c.zeta2 + 1) / 2 - 1))
    assert k.T1 - b.T1 == pytest.approx(t1_b2 * (1 / f2 - 1), rel=1e-12)
    assert k.T2 - b.T2 == pytest.approx(t2_z2 * (1 / f5 - 1), rel=1e-12)
    assert k.Ts1 > b.Ts1
    assert theory.corrected_settling_time_bound(c, n=1) == b
