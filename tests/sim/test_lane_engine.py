"""The lane engine (simulate_batch(engine="lanes")): every run equals fosmc.simulate, to rounding.

One controller class (AFoFxNTSM, the paper's) and the paper's scenario functions,
so that the module compiles one lane driver; every controller is in
test_lane_engine_controllers.py (slow). The lane engine's sines and cosines are
fosmc._lane_math's (within 2 ulp of libm's), so a run differs from the single
run by rounding, which the closed loop carries along: the bounds below are
those of tests/sim/_batch_helpers.py widened to LANE_TRAJ_RTOL and
LANE_METRIC_RTOL (measured at 0.2 s: at most ~1e-13 and ~5e-12, the largest
the chattering, a sum of small torque differences).
"""

import numpy as np
import pytest

from fosmc import Bounds, Drive, control, robots, scenarios
from fosmc.sim import Sensor
from fosmc.sim.batch import simulate_batch

from ._batch_helpers import assert_same_run, single, varied_runs

LANE_TRAJ_RTOL = 1e-9
LANE_METRIC_RTOL = 1e-8

ROBOT = robots.Puma560()
CTRL = control.AFoFxNTSM.paper()
H, T_W = 0.2, 0.1
SC = scenarios.paper_case(2, H)
PERTURBED = ROBOT.perturbed(np.random.default_rng(7), 0.1)

DRIVES = {
    "ideal": Drive(),
    "encoder": Drive(sensor=Sensor(resolution=2 * np.pi / 250_400)),
    "difference": Drive(sensor=Sensor(resolution=1e-5, velocity="difference", cutoff=200.0)),
    "delay": Drive(delay=1),
    "tau_max": Drive(tau_max=(40.0, 60.0, 30.0)),
    "noise seed 1": Drive(noise=(1e-4, 1e-3), seed=1),
    "noise seed 2": Drive(noise=(1e-4, 1e-3), seed=2),
    "all": Drive(50.0, Sensor(1e-5, "difference", 300.0), (1e-5, 0), seed=9, delay=1),
}


def same(batch, b, res, trace=False):
    assert_same_run(batch, b, res, T_W, trace=trace, traj_rtol=LANE_TRAJ_RTOL,
                    metric_rtol=LANE_METRIC_RTOL)  # fmt: skip


def test_every_drive_option_equals_simulate():
    drives = list(DRIVES.values())
    batch = simulate_batch(ROBOT, CTRL, SC, drives=drives, trace=[1, 4, 5], t_w=T_W,
                           engine="lanes")  # fmt: skip
    for b, d in enumerate(drives):
        same(batch, b, single(ROBOT, CTRL, SC, drive=d), trace=b in (1, 4, 5))
    assert batch.saturated[4, -1] > 0  # the saturated drive does saturate
    # the two seeds draw different noise, so the runs differ
    assert batch.summary(5)["rms_whole"] != batch.summary(6)["rms_whole"]


def test_gains_plants_scenarios_and_nominal_models_vary_per_run():
    ctrls, scs, plants, noms = varied_runs(CTRL, SC, ROBOT, PERTURBED)
    batch = simulate_batch(ROBOT, ctrls, scs, plants=plants, nominal=noms, trace=[1, 3],
                           t_w=T_W, engine="lanes")  # fmt: skip
    for b in range(4):
        same(batch, b, single(plants[b], ctrls[b], scs[b], nominal=noms[b]), trace=b in (1, 3))


def test_a_diverging_member_stops_with_its_state_and_the_rest_go_on():
    unbounded = Bounds(q=np.inf, tau=np.inf)
    bounds = [Bounds(), Bounds(q=0.15), Bounds(tau=50.0), Bounds(), unbounded]
    ctrls = [CTRL, CTRL, CTRL, CTRL.replace(delta5=60.0), CTRL.replace(delta4=1e5, delta5=1e5)]
    batch = simulate_batch(ROBOT, ctrls, SC, bounds=bounds, trace=[1, 3], t_w=T_W,
                           engine="lanes")  # fmt: skip
    assert list(batch.diverged) == [False, True, True, False, True]
    assert batch.reason(1) == "tracking error beyond q_bound"
    assert batch.reason(2) == "torque beyond tau_bound"
    assert batch.reason(4) == "non-finite state or torque"
    assert 1 not in batch.traces and 3 in batch.traces
    for b in range(4):
        same(batch, b, single(ROBOT, ctrls[b], SC, bounds=bounds[b]), trace=b == 3)
    # Run 4 blows up with no bound: libm's sines go on past |x| = 2^20, lane_math's give NaN
    # there (fosmc._lane_math), so the lane engine may stop it a few steps earlier.
    blown = single(ROBOT, ctrls[4], SC, bounds=unbounded)
    assert blown.reason == batch.reason(4) and 0 < batch.time[4] <= blown.time


@pytest.mark.parametrize("B", [1, 7, 70])
def test_batch_sizes_one_a_non_multiple_of_the_vector_width_and_two_chunks(B):
    sc = SC if B < 70 else scenarios.paper_case(2, 0.03)
    ctrls = [CTRL.replace(delta4=40.0 + 0.5 * b) for b in range(B)]
    batch = simulate_batch(ROBOT, ctrls, sc, t_w=0.01, trace=[B - 1], engine="lanes")
    for b in sorted({0, B // 2, B - 1}):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], sc), 0.01, trace=b == B - 1,
                        traj_rtol=LANE_TRAJ_RTOL, metric_rtol=LANE_METRIC_RTOL)  # fmt: skip


def test_a_run_is_the_same_whatever_the_batch_around_it():
    ctrls = [CTRL.replace(alpha=0.6 + 0.03 * b) for b in range(11)]
    drives = [Drive(noise=(1e-4, 1e-3), seed=b) if b % 2 else Drive() for b in range(11)]
    whole = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=1, engine="lanes")
    for threads in (2, 3):  # other chunks, other threads: the same numbers, to the bit
        again = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=threads,
                               engine="lanes")  # fmt: skip
        for name in ("rms", "peak_tau", "chattering", "effort", "q", "qd", "tau"):
            np.testing.assert_array_equal(getattr(again, name), getattr(whole, name), name)
    for b in (0, 5, 10):  # alone, in the vector loop's remainder
        alone = simulate_batch(ROBOT, ctrls[b], SC, drives=drives[b], t_w=T_W, engine="lanes")
        assert alone.summary(0) == whole.summary(b)
        np.testing.assert_array_equal(alone.q[0], whole.q[b])


def test_auto_takes_the_lane_engine_where_it_applies_and_runs_otherwise(monkeypatch):
    corke = robots.puma560_corke(3)
    with pytest.raises(ValueError, match=r"robot model .* has no lane twin"):
        simulate_batch(corke, CTRL, SC, t_w=T_W, engine="lanes")
    spread = []
    monkeypatch.setattr("fosmc.sim.batch._spread", lambda *a: spread.append(a))
    simulate_batch(corke, CTRL, SC, t_w=T_W)
    assert len(spread) == 1  # another robot model: one run at a time
    calls = []
    monkeypatch.setattr("fosmc.sim.batch.run_lanes", lambda *a: calls.append(a))
    simulate_batch(ROBOT, CTRL, SC, drives=Drive(noise=(1e-4, 1e-3), seed=1), t_w=T_W)
    assert len(calls) == 1 and len(spread) == 1  # the PUMA, any drive: the lane engine
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate_batch(ROBOT, CTRL, SC, engine="simd")


def test_chunks_hold_at_most_64_runs_and_a_bounded_number_of_steps():
    from fosmc.sim._lane_batch import LANE_STEPS_PER_CALL, lane_chunks

    assert lane_chunks(1, 2) == [(0, 1)]
    assert lane_chunks(40, 2) == [(0, 24), (24, 40)]
    assert lane_chunks(200, 1, 2) == [(0, 64), (64, 128), (128, 192), (192, 200)]
    long = lane_chunks(64, 1, LANE_STEPS_PER_CALL // 16)  # 16 runs a chunk at most
    assert long == [(0, 16), (16, 32), (32, 48), (48, 64)]
    assert lane_chunks(64, 1, 10**9) == [(i, i + 8) for i in range(0, 64, 8)]  # never below 8


def test_simulate_many_on_the_lanes_gives_each_run_to_rounding_and_refuses_what_they_cannot():
    from fosmc.sim import SimulationDiverged
    from fosmc.sim.many import Run, simulate_many

    from ._batch_helpers import close

    runs = [Run(ROBOT, CTRL, SC, drive=d) for d in DRIVES.values()]
    runs.append(Run(ROBOT, CTRL, SC, bounds=Bounds(q=1e-5)))  # diverges at once
    for run, got in zip(runs, simulate_many(runs, engine="lanes"), strict=True):
        want = single(ROBOT, CTRL, SC, drive=run.drive, bounds=run.bounds)
        if isinstance(want, SimulationDiverged):
            assert isinstance(got, SimulationDiverged) and got.reason == want.reason
            continue
        for f in ("q", "qd", "tau", "s", "adaptive"):
            assert close(getattr(want, f), getattr(got, f), LANE_TRAJ_RTOL), f
    corke = Run(robots.puma560_corke(3), CTRL, SC)
    with pytest.raises(ValueError, match="cannot run on the lane engine"):
        simulate_many([corke], engine="lanes")
