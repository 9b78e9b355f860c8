"""simulate_batch refuses bad input at the boundary, naming the run, before compiling anything."""

import numpy as np
import pytest

from fosmc import Bounds, Drive, control, robots, scenarios
from fosmc.sim.batch import simulate_batch

ROBOT = robots.Puma560()
CTRL = control.AFoFxNTSM.paper()
SC = scenarios.paper_case(2, 0.05)


def _batch(**kw):
    args = {"robot": ROBOT, "controllers": [CTRL, CTRL], "scenarios": SC, "t_w": 0.01}
    args.update(kw)
    return simulate_batch(**args)


def test_sequences_of_different_lengths():
    with pytest.raises(ValueError, match=r"one length B.*controllers: 2.*drives: 3"):
        _batch(drives=[Drive()] * 3)


def test_an_empty_batch():
    with pytest.raises(ValueError, match=r"at least one run"):
        _batch(controllers=[])


def test_controllers_of_two_classes():
    with pytest.raises(ValueError, match=r"same controller class"):
        _batch(controllers=[CTRL, control.SMC.paper()])


def test_a_run_that_is_no_controller_is_named():
    with pytest.raises(TypeError, match=r"run 1: controller must be a fosmc.control.Controller"):
        _batch(controllers=[CTRL, "SMC"])


def test_horizons_differ():
    with pytest.raises(ValueError, match=r"same horizon"):
        _batch(scenarios=[SC, scenarios.paper_case(2, 0.06)])


def test_scenario_functions_differ():
    other = SC.replace(external=scenarios.no_external, external_params=np.zeros(1))
    with pytest.raises(ValueError, match=r"same scenario external function"):
        _batch(scenarios=[SC, other])


def test_a_scenario_of_another_number_of_joints():
    two = scenarios.joint_sinusoid(2, horizon=0.05)
    with pytest.raises(ValueError, match=r"run 1: scenario has 2 joints, robot has 3"):
        _batch(scenarios=[SC, two])


def test_another_robot_model_in_the_batch():
    with pytest.raises(ValueError, match=r"same robot model"):
        _batch(plants=[ROBOT, robots.puma560_corke(3)])


def test_nan_in_a_plant_is_named():
    params = ROBOT.kernel().params.copy()
    params[0] = np.nan

    class NaNPuma(type(ROBOT)):
        def kernel(self):
            k = super().kernel()
            return k._replace(params=params)

    bad = NaNPuma()
    with pytest.raises(ValueError, match=r"run 1: plant parameters.*finite"):
        _batch(plants=[ROBOT, bad])


def test_nan_in_a_scenario_changed_in_place():
    sc = scenarios.paper_case(2, 0.05)
    sc.q0[1] = np.nan
    with pytest.raises(ValueError, match=r"run 0: q0"):
        _batch(scenarios=[sc, SC])


@pytest.mark.parametrize("trace", [[2], [-1], [True], [0.0]])
def test_trace_indices(trace):
    with pytest.raises(ValueError, match=r"trace must list run indices in \[0, 2\)"):
        _batch(trace=trace)


def test_a_run_traced_twice():
    with pytest.raises(ValueError, match=r"trace lists run 1 twice"):
        _batch(trace=[1, 1])


@pytest.mark.parametrize("t_w", [0.0, 0.05, 1e-4, np.nan])
def test_a_window_without_two_samples(t_w):
    with pytest.raises(ValueError, match=r"t_w"):
        _batch(t_w=t_w)


def test_wrong_types():
    with pytest.raises(TypeError, match=r"drives must be one Drive or a sequence"):
        _batch(drives="ideal")
    with pytest.raises(TypeError, match=r"run 0: bounds must be a fosmc.sim.Bounds"):
        _batch(bounds=[1.0, Bounds()])
    with pytest.raises(TypeError, match=r"robot must be a fosmc.robots.Manipulator"):
        _batch(robot="puma")


def test_traces_beyond_the_memory_limit(monkeypatch):
    import fosmc.sim.batch as batch_module

    monkeypatch.setattr(batch_module, "memory_limit", lambda: (10**5, "a test's limit"))
    with pytest.raises(ValueError, match=r"trace fewer runs or split the batch"):
        _batch(trace=[0, 1])
