"""The lane engine's vectorised control tick for FoFxNTSM's SOE law (known bounds ι): the
cases of tests/sim/_lane_tick_cases.py, as for AFoFxNTSM (test_lane_tick.py)."""

import pytest

from fosmc import control

from . import _lane_tick_cases as cases

CTRL = control.FoFxNTSM.paper().replace(iota1=1.0, iota2=0.5, iota3=0.1)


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
    print(f"FoFxNTSM over {cases.H} s: metrics to {metric:.2e}, trajectories to {traj:.2e}")
