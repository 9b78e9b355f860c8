"""The lane engine's vectorised control tick (fosmc.sim._lane_tick) for AFoFxNTSM's SOE law,
and the choice of the tick: vectorised where the law and nominal model have lane twins, run
by run otherwise. The cases: tests/sim/_lane_tick_cases.py (FoFxNTSM's: test_lane_tick_fixed.py).
"""

import numpy as np
import pytest

from fosmc import Drive, control, robots
from fosmc.sim._batch_pack import law_arrays
from fosmc.sim._lane_tick import tick_twins
from fosmc.sim.batch import simulate_batch

from . import _lane_tick_cases as cases

CTRL = control.AFoFxNTSM.paper()


class _Layout:  # what tick_twins reads of fosmc.sim._batch_bind.BatchLayout
    def __init__(self, ck):
        self.gains, self.est_counts = type(ck.gains), (0, 0)
        self.const_ndims = tuple(a.ndim for a in ck.ops.const)


def _twins(ctrl, nominal=cases.ROBOT):
    ck = ctrl.lower(3, 1e-3, 0.2)
    C, LC, _ = law_arrays("ops.const", [ck.ops.const])
    return tick_twins(ck.law, nominal.kernel().mass_bias, _Layout(ck), (C, LC), 3)


def test_the_tick_is_vectorised_for_the_soe_laws_and_run_by_run_otherwise(monkeypatch):
    assert _twins(CTRL) == ("fosmc.control._fosmc_law_lanes.afosmc_lanes",
                            "fosmc.robots._puma560_akb_lanes.akb_nominal_lane")  # fmt: skip
    assert _twins(control.FoFxNTSM.paper())[0] == "fosmc.control._fosmc_law_lanes.fosmc_lanes"
    assert _twins(CTRL.replace(fractional_method="gl")) is None  # another law kernel
    assert _twins(control.ComputedTorquePD.paper()) is None
    assert _twins(CTRL, nominal=robots.puma560_corke(3)) is None  # another nominal model
    seen = cases.vectorised(monkeypatch)
    simulate_batch(cases.ROBOT, CTRL, cases.SC, t_w=cases.T_W, engine="lanes")
    simulate_batch(cases.ROBOT, control.ComputedTorquePD.paper(), cases.SC, t_w=cases.T_W,
                   drives=Drive(noise=(1e-4, 1e-3), seed=1), engine="lanes")  # fmt: skip
    assert seen == [True, False]


def test_runs_with_their_own_gains_orders_layers_and_drives_equal_simulate(monkeypatch):
    cases.check_varied_runs(CTRL, monkeypatch)


def test_a_diverging_member_and_a_tick_every_step():
    cases.check_a_diverging_member_and_the_control_period(CTRL)


@pytest.mark.parametrize("B", [1, 7, 70])
def test_batch_sizes_one_a_non_multiple_of_the_vector_width_and_two_chunks(B):
    cases.check_batch_sizes(CTRL, B)


def test_a_run_is_the_same_whatever_the_batch_around_it():
    cases.check_a_run_is_the_same_whatever_the_batch_around_it(CTRL)


def test_the_paper_run_agrees_far_within_the_bounds():
    metric, traj = cases.agreement(CTRL)
    assert metric < 1e-10 and traj < 1e-11, (metric, traj)
    print(f"AFoFxNTSM over {cases.H} s: metrics to {metric:.2e}, trajectories to {traj:.2e}")
    assert np.isfinite(metric)
