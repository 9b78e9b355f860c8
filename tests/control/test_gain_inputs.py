"""The first round's leftovers on gains and models (issue 27): each refused by name."""

import numpy as np
import pytest

from fosmc import control, robots
from fosmc.cli import main
from fosmc.robots.dh import DHLink, DHRobot
from fosmc.robots.puma560 import AKB_INERTIA


@pytest.mark.parametrize("name", control.available())
def test_a_gain_set_to_true_or_a_string_is_refused_by_its_name(name):
    ctrl = control.get(name).paper()
    gain = next(iter(type(ctrl).RANGES))
    for bad in (True, np.True_, "2.0"):
        with pytest.raises(TypeError, match=f"{gain} must be a real number, got"):
            ctrl.replace(**{gain: bad})


@pytest.mark.parametrize(("name", "gain"), [("AFoFxNTSM", "l_hat0"), ("ATDENTSM", "mbar")])
@pytest.mark.parametrize("bad", ["abc", None, (True, 1.0, 1.0), ("1", "2", "3")])
def test_a_vector_gain_of_strings_or_bools_is_refused_by_its_name(name, gain, bad):
    with pytest.raises(TypeError, match=f"{gain} must hold real numbers"):
        control.get(name).paper().replace(**{gain: bad})


@pytest.mark.parametrize("name", control.available())
def test_an_unknown_gain_keyword_lists_the_gains(name):
    cls = control.get(name)
    with pytest.raises(TypeError, match=f"{name} has no gain 'gain'; its gains are "):
        cls(gain=1.0)
    with pytest.raises(TypeError, match="has no gain 'delta_1'; its gains are "):
        cls.paper().replace(delta_1=1.0)


def test_negative_inertia_constants_are_refused_with_a_clear_error():
    with pytest.raises(ValueError, match="mass matrix that is not positive definite"):
        robots.Puma560(inertia=-AKB_INERTIA)
    bad = AKB_INERTIA.copy()
    bad[0] = -1.0  # I1 alone: M11 = Im1 + I1 + ... goes negative somewhere
    with pytest.raises(ValueError, match="not positive definite: at q = "):
        robots.Puma560(inertia=bad, motor_inertia=np.zeros(3))
    with pytest.raises(ValueError, match="motor_inertia must be >= 0"):
        robots.Puma560(motor_inertia=[1.14, -4.71, 0.827])
    robots.Puma560(inertia=1.1 * AKB_INERTIA)  # AKB's own signs (I8 < 0) are fine
    with pytest.raises(ValueError, match="I2 must lie in"):
        robots.TwoLinkPlanar(I2=-0.1)
    link = DHLink(a=0.5, mass=1.0, inertia=(0.1, -0.2, 0.1, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="link 0's inertia must be positive semi-definite"):
        DHRobot([link])
    with pytest.raises(ValueError, match="link 0's motor_inertia must be >= 0"):
        DHRobot([DHLink(a=0.5, mass=1.0, motor_inertia=-1.0)])


def test_soe_with_an_absurd_horizon_is_refused_up_front(capsys):
    """``fosmc soe 0.5 --horizon 1e9`` ended in a MemoryError traceback."""
    assert main(["soe", "0.5", "--horizon", "1e9"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fosmc: error: --horizon 1e+09 s at --dt 0.0001 s is 1e+13 steps")
    assert "shorten the horizon" in err and "Traceback" not in err
