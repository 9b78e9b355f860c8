"""Inputs the front door must refuse, and valid ones it must take (issue 27, second round)."""

import dataclasses
import math

import numpy as np
import pytest

import fosmc
from fosmc import Drive, control, robots, scenarios
from fosmc.plots import plot_result
from fosmc.sim import Sensor

ROBOT = robots.Puma560()
CTRL = control.SMC.paper()
SC = scenarios.paper_case(2, 0.01)


@pytest.mark.parametrize("name", ["dt", "control_dt"])
def test_a_bool_is_no_period(name):
    with pytest.raises(TypeError, match=f"{name} must be a real number, got True"):
        fosmc.simulate(ROBOT, CTRL, SC, **{name: True})


def test_control_dt_longer_than_the_horizon_is_refused():
    with pytest.raises(ValueError, match="control_dt must not exceed the scenario's horizon"):
        fosmc.simulate(ROBOT, CTRL, SC, dt=1e-4, control_dt=0.02)
    fosmc.simulate(ROBOT, CTRL, SC, dt=1e-4, control_dt=0.01)  # one period: the horizon


def test_float32_periods_are_the_decimals_they_show():
    """``float(np.float32(1e-4))`` is 9.99999974737875e-05, of which 1e-3 is no multiple."""
    ref = fosmc.simulate(ROBOT, CTRL, SC, dt=1e-4, control_dt=1e-3)
    for dt, cdt in [(np.float32(1e-4), 1e-3), (np.float32(1e-4), np.float32(1e-3)),
                    (1e-4, np.float64(1e-3))]:  # fmt: skip
        res = fosmc.simulate(ROBOT, CTRL, SC, dt=dt, control_dt=cdt)
        assert res.settings["dt"] == 1e-4 and res.settings["control_dt"] == 1e-3
        np.testing.assert_array_equal(res.q, ref.q)  # the same compiled loop, the same numbers
    rt = CTRL.runtime(ROBOT, control_dt=np.float32(1e-3), horizon=np.float32(0.5))
    assert (rt.control_dt, rt.horizon) == (1e-3, 0.5)


@pytest.mark.parametrize("cutoff", [np.float32(200.0), np.int64(200), np.float64(200.0), 200])
def test_numpy_cutoffs_are_taken(cutoff):
    s = Sensor(velocity="difference", cutoff=cutoff)
    assert type(s.cutoff) is float and s.cutoff == 200.0
    assert s.filter_coefficient(1e-3) == math.exp(-2 * math.pi * 200.0 * 1e-3)


@pytest.mark.parametrize("cutoff", [True, np.True_, "200", -1.0, math.nan, 0])
def test_bad_cutoffs_are_refused(cutoff):
    with pytest.raises(ValueError, match="cutoff must be a frequency"):
        Sensor(velocity="difference", cutoff=cutoff)


def test_a_cutoff_whose_filter_constant_rounds_to_one_is_refused():
    sensor = Sensor(velocity="difference", cutoff=1e-15)
    with pytest.raises(ValueError, match="rounds to 1: the velocity would stay 0"):
        fosmc.simulate(ROBOT, CTRL, SC, drive=Drive(sensor=sensor))
    assert Sensor(velocity="difference", cutoff=1e-10).filter_coefficient(1e-3) < 1.0


@pytest.mark.parametrize("r", [5e-324, 1e-310, 1e-300, (0.0, 1e-320, 0.0)])
def test_a_subnormal_or_absurdly_fine_resolution_is_refused(r):
    """A subnormal resolution made the run diverge at t = 0 (q / r overflows)."""
    with pytest.raises(ValueError, match=r"resolution must be 0 \(exact\) or at least 1e-15 rad"):
        Sensor(resolution=r)


def test_fine_but_real_resolutions_are_taken():
    res = fosmc.simulate(ROBOT, CTRL, SC, drive=Drive(sensor=Sensor(resolution=1e-15)))
    assert np.all(np.isfinite(res.q))


def test_a_result_with_nan_is_not_plotted_in_silence():
    res = fosmc.simulate(ROBOT, CTRL, SC)
    q = res.q.copy()
    q[5, 1] = np.nan
    with pytest.raises(ValueError, match=r"res.q must be finite to be plotted; entry \(5, 1\)"):
        plot_result(dataclasses.replace(res, q=q))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("q0", np.ma.masked_array([0.1, 0.2, 0.3], [0, 1, 0]), "q0 must be a plain array"),
        ("q0", np.array([True, False, True]), "q0 must hold real numbers"),
        ("qd0", np.ma.masked_array(np.zeros(3), [1, 0, 0]), "qd0 must be a plain array"),
    ],
)
def test_bools_and_masked_arrays_are_no_initial_states(field, value, match):
    """A masked array's mask would be dropped in silence by the cast to float."""
    with pytest.raises(TypeError, match=match):
        SC.replace(**{field: value})
