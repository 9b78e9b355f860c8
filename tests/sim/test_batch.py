"""simulate_batch: every run equals fosmc.simulate of its settings, metrics equal fosmc.metrics.

One controller class (AFoFxNTSM, the paper's) and one scenario function, so that
the whole module compiles one batch loop; every controller is in
test_batch_controllers.py (slow), the refused inputs in test_batch_inputs.py.
fosmc.sim.many.simulate_many on that loop is here too: each run as fosmc.simulate
gives it, whatever the runs around it (the trajectories to TRAJ_RTOL = 1e-12 of
each signal's scale, measured bitwise; the same runs in batches of other sizes
come from the same compiled loop, and must be equal to the bit).
"""

import numpy as np
import pytest

from fosmc import Bounds, Drive, control, metrics, robots, scenarios
from fosmc.experiments.realism.runner import saturation
from fosmc.sim import Sensor, SimulationDiverged, SimulationResult
from fosmc.sim.batch import simulate_batch
from fosmc.sim.many import Run, RunSummary, simulate_many

from ._batch_helpers import METRIC_RTOL, TRAJ_RTOL, assert_same_run, close, single, varied_runs

ROBOT = robots.Puma560()
CTRL = control.AFoFxNTSM.paper()
H, T_W = 0.2, 0.1
SC = scenarios.paper_case(2, H)
RNG = np.random.default_rng(7)
PERTURBED = ROBOT.perturbed(RNG, 0.1)

DRIVES = {
    "ideal": Drive(),
    "encoder": Drive(sensor=Sensor(resolution=2 * np.pi / 250_400)),
    "difference": Drive(sensor=Sensor(resolution=1e-5, velocity="difference", cutoff=200.0)),
    "noise seed 1": Drive(noise=(1e-4, 1e-3), seed=1),
    "noise seed 2": Drive(noise=(1e-4, 1e-3), seed=2),
    "delay": Drive(delay=1),
    "tau_max": Drive(tau_max=(40.0, 60.0, 30.0)),
    "all": Drive(50.0, Sensor(1e-5, "difference", 300.0), (1e-5, 0), seed=9, delay=1),
}


def test_every_drive_option_equals_simulate():
    drives = list(DRIVES.values())
    batch = simulate_batch(ROBOT, CTRL, SC, drives=drives, trace=[1, 5, 7], t_w=T_W, engine="runs")
    assert len(batch) == len(drives)
    for b, d in enumerate(drives):
        res = single(ROBOT, CTRL, SC, drive=d)
        assert_same_run(batch, b, res, T_W, trace=b in (1, 5, 7))
    # the two seeds draw different noise, so the runs differ
    assert batch.summary(3)["rms_whole"] != batch.summary(4)["rms_whole"]


def test_time_in_saturation_equals_the_realism_rule():
    drive = DRIVES["tau_max"]
    batch = simulate_batch(ROBOT, CTRL, SC, drives=[drive, Drive()], t_w=T_W, engine="runs")
    res = single(ROBOT, CTRL, SC, drive=drive)
    want = saturation(res.tau, np.asarray(drive.tau_max))
    assert want[-1] > 0  # it does saturate
    np.testing.assert_array_equal(batch.saturated[0], want)
    assert batch.saturation(0)["saturated_seconds"] == want[-1] * res.time[-1]
    np.testing.assert_array_equal(batch.saturated[1], np.zeros(4))
    row = batch.row(0)
    assert row["status"] == "ok" and row["saturated_any"] == want[-1]
    assert row["rms_steady"] == batch.summary(0)["rms_steady"]


def test_gains_plants_scenarios_and_nominal_models_vary_per_run():
    ctrls, scs, plants, noms = varied_runs(CTRL, SC, ROBOT, PERTURBED)
    batch = simulate_batch(ROBOT, ctrls, scs, plants=plants, nominal=noms, trace=[1, 3],
                           t_w=T_W, engine="runs")  # fmt: skip
    for b in range(4):
        res = single(plants[b], ctrls[b], scs[b], nominal=noms[b])
        assert_same_run(batch, b, res, T_W, trace=b in (1, 3))


def test_a_diverging_member_stops_with_its_state_and_the_rest_go_on():
    unbounded = Bounds(q=np.inf, tau=np.inf)
    bounds = [Bounds(), Bounds(q=0.15), Bounds(tau=50.0), Bounds(), unbounded]
    ctrls = [CTRL, CTRL, CTRL, CTRL.replace(delta5=60.0), CTRL.replace(delta4=1e5, delta5=1e5)]
    batch = simulate_batch(ROBOT, ctrls, SC, bounds=bounds, trace=[1, 3], t_w=T_W, engine="runs")
    assert list(batch.diverged) == [False, True, True, False, True]
    assert batch.reason(1) == "tracking error beyond q_bound"
    assert batch.reason(2) == "torque beyond tau_bound"
    assert batch.reason(4) == "non-finite state or torque"
    assert 1 not in batch.traces and 3 in batch.traces
    assert batch.time[1] < H and batch.time[2] < H and batch.time[0] == pytest.approx(H)
    for b in range(5):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], SC, bounds=bounds[b]), T_W,
                        trace=b == 3)  # fmt: skip


@pytest.mark.parametrize("B", [1, 5, 7])
def test_batch_sizes_one_and_not_a_multiple_of_the_vector_width(B):
    ctrls = [CTRL.replace(delta4=40.0 + 5 * b) for b in range(B)]
    batch = simulate_batch(ROBOT, ctrls, SC, t_w=T_W, trace=[B - 1], engine="runs")
    for b in range(B):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], SC), T_W, trace=b == B - 1)


def test_a_run_is_the_same_whatever_the_batch_around_it(monkeypatch):
    ctrls = [CTRL.replace(alpha=0.6 + 0.05 * b) for b in range(6)]
    drives = [Drive(noise=(1e-4, 1e-3), seed=b) for b in range(6)]
    whole = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=2, engine="runs")
    for threads in (1, 3):  # other chunks on other threads: the same numbers, to the bit
        again = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=threads,
                               engine="runs")  # fmt: skip
        np.testing.assert_array_equal(again.rms, whole.rms)
        np.testing.assert_array_equal(again.q, whole.q)
    monkeypatch.setattr("fosmc.sim.batch.STEPS_PER_CALL", 1)  # one run a compiled call
    for threads in (1, 2):
        again = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=threads,
                               engine="runs")  # fmt: skip
        np.testing.assert_array_equal(again.chattering, whole.chattering)
        np.testing.assert_array_equal(again.qd, whole.qd)
    for b in (0, 3, 5):
        alone = simulate_batch(ROBOT, ctrls[b], SC, drives=drives[b], t_w=T_W, engine="runs")
        assert alone.summary(0) == whole.summary(b)
        np.testing.assert_array_equal(alone.q[0], whole.q[b])


def test_a_large_batch():
    B, sc = 256, scenarios.paper_case(2, 0.03)
    rng = np.random.default_rng(3)
    alphas, d4 = rng.uniform(0.5, 0.95, B), rng.uniform(20, 80, B)
    ctrls = [CTRL.replace(alpha=float(a), delta4=float(d)) for a, d in zip(alphas, d4)]
    drives = [Drive(noise=(1e-5, 1e-4), seed=b) for b in range(B)]
    batch = simulate_batch(ROBOT, ctrls, sc, drives=drives, t_w=0.01, engine="runs")
    assert not batch.diverged.any()
    for b in (0, 1, 100, 254, 255):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], sc, drive=drives[b]), 0.01)


MANY_FIELDS = ("time", "q", "qd", "q_ref", "tau", "s", "adaptive")


def _many_runs():  # one law (one compiled loop); horizons and periods make other batches
    pert = ROBOT.perturbed(np.random.default_rng(4), 0.2)
    return [
        Run(ROBOT, CTRL, SC),
        Run(ROBOT, CTRL.replace(delta4=60.0), SC),
        Run(ROBOT, CTRL.replace(alpha=0.6), SC, drive=Drive(seed=7, noise=(1e-4, 1e-3))),
        Run(pert, CTRL, SC.replace(q0=SC.q0 + 0.01), nominal=ROBOT),
        Run(ROBOT, CTRL, SC, bounds=Bounds(q=1e-5)),  # diverges at once
        Run(ROBOT, CTRL, scenarios.paper_case(2, 0.03)),  # another horizon
        Run(ROBOT, CTRL, SC, control_dt=5e-4),  # another control period
        Run(ROBOT, CTRL, SC, drive=Drive(delay=1)),
    ]


def _same_result(a, b, exact):
    if isinstance(a, SimulationDiverged):
        assert isinstance(b, SimulationDiverged)
        assert str(a) == str(b) and a.reason == b.reason and a.time == b.time
        return
    assert isinstance(b, SimulationResult)
    assert a.settings == b.settings
    for f in MANY_FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert np.array_equal(x, y) if exact else close(x, y, TRAJ_RTOL), f


def test_simulate_many_gives_each_run_as_simulate_whatever_the_batch():
    runs = _many_runs()
    out = simulate_many(runs, engine="runs")
    assert len(out) == len(runs)
    assert isinstance(out[4], SimulationDiverged)
    for run, got, alone in zip(runs, out, simulate_many(runs), strict=True):
        want = single(run.robot, run.controller, run.scenario, nominal=run.nominal,
                      drive=run.drive, bounds=run.bounds,
                      control_dt=run.control_dt or 1e-3)  # fmt: skip
        _same_result(want, alone, exact=True)  # engine="simulate": simulate's own loop
        _same_result(want, got, exact=False)
    for kw in ({"batch": 1}, {"batch": 2, "threads": 2}):  # other batches, other threads
        for a, b in zip(out, simulate_many(runs, engine="runs", **kw), strict=True):
            _same_result(a, b, exact=True)
    rev = simulate_many(runs[::-1], engine="runs")[::-1]  # other neighbours
    for a, b in zip(out, rev, strict=True):
        _same_result(a, b, exact=True)


def test_simulate_many_raises_or_returns_a_refused_run_in_its_place():
    runs = [Run(ROBOT, CTRL, SC), Run(ROBOT, CTRL, SC, control_dt=3e-4)]  # 3e-4 / 1e-4 is fine
    runs.append(Run(ROBOT, CTRL, SC, control_dt=1.5e-4))  # not a multiple of dt
    for engine in ("simulate", "runs"):
        with pytest.raises(ValueError, match="multiple"):
            simulate_many(runs, engine=engine)
        out = simulate_many(runs, errors="return", engine=engine)
        assert isinstance(out[0], SimulationResult) and isinstance(out[1], SimulationResult)
        assert isinstance(out[2], ValueError) and "multiple" in str(out[2])


def test_simulate_many_refuses_bad_arguments():
    with pytest.raises(TypeError, match=r"runs\[1\]"):
        simulate_many([Run(ROBOT, CTRL, SC), (ROBOT, CTRL, SC)])
    for kw, match in (({"engine": "fast"}, "engine"), ({"errors": "ignore"}, "errors"),
                      ({"batch": 0}, "batch"), ({"threads": 0}, "threads")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            simulate_many([Run(ROBOT, CTRL, SC)], **kw)
    assert simulate_many([]) == []


def test_simulate_many_metrics_only_gives_each_runs_accumulated_metrics():
    runs = _many_runs()
    out = simulate_many(runs, engine="runs", metrics_only=True, t_w=0.02, settle=1e-3)
    for run, got in zip(runs, out, strict=True):
        want = single(run.robot, run.controller, run.scenario, nominal=run.nominal,
                      drive=run.drive, bounds=run.bounds,
                      control_dt=run.control_dt or 1e-3)  # fmt: skip
        if isinstance(want, SimulationDiverged):
            assert isinstance(got, SimulationDiverged) and str(got) == str(want)
            continue
        assert isinstance(got, RunSummary) and got.settings == want.settings
        for w, win in enumerate(metrics.WINDOWS):
            for name, fn in (("rms", metrics.rms), ("peak_tau", metrics.peak_torque),
                             ("chattering", metrics.chattering)):  # fmt: skip
                assert close(getattr(got, name)[w], fn(want, win, 0.02), METRIC_RTOL), name
            assert close(got.effort[w], metrics.control_effort(want, win, 0.02), METRIC_RTOL)
        assert close(got.settling, metrics.settling_time(want, 1e-3), METRIC_RTOL)
        assert close(got.adaptive, want.adaptive[-1], METRIC_RTOL)
    with pytest.raises(ValueError, match="metrics_only needs a batch engine"):
        simulate_many(runs, metrics_only=True)
