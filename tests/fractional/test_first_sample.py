"""first_sample: the first output of the singular RL term, point value or mean over [0, h]."""

import functools
from math import gamma

import numpy as np
import pytest

import fosmc
from fosmc import control, robots, scenarios
from fosmc.fractional import StreamingOperator

ROBOT = robots.Puma560()


@pytest.mark.parametrize("h", [1e-3, 1e-4])
@pytest.mark.parametrize("alpha", [0.1, 0.5, 0.9])
def test_first_output_of_a_constant(alpha, h):
    x0 = 2.5
    ys = {
        f: StreamingOperator(alpha, h, first_sample=f, horizon=1.0).run(np.full(300, x0))
        for f in ("point", "mean")
    }
    assert ys["point"][0] == pytest.approx(x0 * h**-alpha / gamma(1 - alpha), rel=1e-13)
    assert ys["mean"][0] == pytest.approx(x0 * h**-alpha / gamma(2 - alpha), rel=1e-13)
    assert ys["mean"][0] / ys["point"][0] == pytest.approx(1 / (1 - alpha), rel=1e-13)
    np.testing.assert_array_equal(ys["mean"][1:], ys["point"][1:])
    # ... and later outputs are the RL derivative of the constant, x0 t^-α / Γ(1-α)
    # (sample k is t = k h; so "point" repeats, at t = 0, the value of sample 1)
    t = h * np.arange(1, 300)
    np.testing.assert_allclose(ys["point"][1:], x0 * t**-alpha / gamma(1 - alpha), rtol=1e-6)


def test_only_the_first_output_changes(rng):
    x = rng.standard_normal((500, 3)).cumsum(axis=0) * 0.01 + 1.0
    a, b = (
        StreamingOperator(0.9, 1e-3, first_sample=f, horizon=1.0, channels=3).run(x)
        for f in ("point", "mean")
    )
    np.testing.assert_array_equal(a[1:], b[1:])
    np.testing.assert_allclose(b[0] / a[0], 10.0, rtol=1e-12)  # 1 / (1 - α)
    pa, pb = (StreamingOperator(0.9, 1e-3, first_sample=f).coefficients for f in ("point", "mean"))
    diff = np.nonzero(pa != pb)[0]
    assert diff.tolist() == [8]  # start_gain, the first sample's output gain


def test_default_is_point():
    a = StreamingOperator(0.7, 1e-3)
    b = StreamingOperator(0.7, 1e-3, first_sample="point")
    assert a.first_sample == "point"
    np.testing.assert_array_equal(a.coefficients, b.coefficients)
    assert "first_sample" not in repr(a)
    assert "first_sample='mean'" in repr(StreamingOperator(0.7, 1e-3, first_sample="mean"))


@pytest.mark.parametrize(
    ("order", "kw"),
    [
        (0.5, {"kind": "caputo"}), (0.5, {"method": "gl"}), (0.5, {"method": "oustaloup"}),
        (-0.5, {}), (0.0, {}), (1.0, {}),
    ],
)  # fmt: skip
def test_mean_only_for_the_singular_rl_term(order, kw):
    StreamingOperator(order, 1e-3, first_sample="point", horizon=0.1, **kw)  # accepted
    with pytest.raises(ValueError, match="first_sample='mean' applies only to the RL derivative"):
        StreamingOperator(order, 1e-3, first_sample="mean", horizon=0.1, **kw)


def test_unknown_choice():
    with pytest.raises(ValueError, match="unknown first_sample 'midpoint'"):
        StreamingOperator(0.5, 1e-3, first_sample="midpoint")
    with pytest.raises(ValueError, match="unknown first_sample 'midpoint'"):
        control.FoFxNTSM(first_sample="midpoint")


def test_controller_field():
    for cls in (control.FoFxNTSM, control.AFoFxNTSM, control.FxNTSM):
        assert cls.paper().first_sample == "point"
        assert cls(first_sample="mean").first_sample == "mean"
    with pytest.raises(ValueError, match="fractional_kind='caputo' is not offered"):
        control.AFoFxNTSM(first_sample="mean", fractional_kind="caputo")
    with pytest.raises(ValueError, match="and fractional_method='soe'"):
        control.FoFxNTSM(first_sample="mean", fractional_method="gl")
    # lower(): only the D^α ε operator (ops.const[1]) changes, and only its start gain
    a = control.AFoFxNTSM.paper().lower(3, 1e-3, 1.0)
    b = control.AFoFxNTSM(first_sample="mean").lower(3, 1e-3, 1.0)
    assert a.law is b.law
    np.testing.assert_array_equal(a.gains, b.gains)
    for part in ("const", "state"):
        for i, (x, y) in enumerate(zip(getattr(a.ops, part), getattr(b.ops, part), strict=True)):
            changed = np.nonzero(x != y)[0].tolist()
            assert changed == ([8] if (part, i) == ("const", 1) else []), (part, i)


@functools.cache
def _case2(control_dt: float, first_sample: str) -> fosmc.SimulationResult:
    ctrl = control.AFoFxNTSM.paper().replace(first_sample=first_sample)
    return fosmc.simulate(ROBOT, ctrl, scenarios.paper_case(2, 1.0), dt=1e-4,
                          control_dt=control_dt)  # fmt: skip


@pytest.mark.parametrize("cdt", [1e-3, 1e-4])
def test_closed_loop_first_tick_and_later(cdt):
    point, mean = _case2(cdt, "point"), _case2(cdt, "mean")
    ctrl = control.AFoFxNTSM.paper()
    a = ctrl.alpha
    e0 = point.error[0]
    # the first tick's torque moves by -M(q0) δ3 ε(0) h^-α (1/Γ(2-α) - 1/Γ(1-α)) exactly
    dfd = e0 * cdt**-a * (1 / gamma(2 - a) - 1 / gamma(1 - a))
    expected = -ROBOT.mass_matrix(point.q[0]) @ (ctrl.delta3 * dfd)
    np.testing.assert_allclose(mean.tau[0] - point.tau[0], expected, rtol=1e-9)
    assert np.all(np.abs(mean.tau[0] - point.tau[0]) > 100.0)
    # after a few hundred ms the runs agree closely: on t >= 0.3 s, measured 6.8e-5 /
    # 5.5e-5 rad in q and 0.083 / 0.068 N m in τ (of about 17 N m) at control_dt 1e-3 / 1e-4
    late = point.time >= 0.3
    dq = np.abs(mean.q - point.q)[late].max()
    dtau = np.abs(mean.tau - point.tau)[late].max()
    assert dq < 2e-4 and dtau < 0.2, (dq, dtau)


def test_closed_loop_default_unchanged():
    point = _case2(1e-3, "point")
    # the first tick's torque of AFoFxNTSM.paper(), Case 2, before first_sample existed
    np.testing.assert_allclose(point.tau[0], [1208.16147593, 680.37277626, -2291.02676385],
                               rtol=1e-9)  # fmt: skip
    d = fosmc.simulate(ROBOT, control.AFoFxNTSM.paper(), scenarios.paper_case(2, 1.0),
                       dt=1e-4, control_dt=1e-3)  # fmt: skip
    for name in ("q", "qd", "tau", "s", "adaptive"):
        np.testing.assert_array_equal(getattr(d, name), getattr(point, name))


def test_mean_makes_the_first_tick_cancel_the_surface_step():
    """With "mean", V = ½ sᵀs (22) falls at the first tick too (Case 1, control_dt 1e-3).

    With "point" the surface's first step δ3 ε(0) h^(1-α) / Γ(2-α) is cancelled only by a
    tenth (Γ(2-α)/Γ(1-α) = 1-α), and V rises from tick 0 to 1 (measured +6.7, then
    -18.8); with "mean" the law's first D^α ε is that step divided by h (measured -15.9).
    """
    sc = scenarios.paper_case(1, 0.05)
    dv = {}
    for f in ("point", "mean"):
        res = fosmc.simulate(ROBOT, control.FoFxNTSM(first_sample=f), sc, dt=1e-4,
                             control_dt=1e-3)  # fmt: skip
        dv[f] = np.diff(res.V[:-1][::10])  # one sample per tick (the last has none)
    assert dv["point"][0] > 0
    assert np.all(dv["mean"] < 0)
