"""The vectorised control tick's cases (fosmc.sim._lane_tick), for one law class a file.

Each run of a batch on the lane engine whose tick is vectorised (FoFxNTSM's and
AFoFxNTSM's SOE laws on the AKB PUMA's nominal model) equals fosmc.simulate to
rounding, at the bounds of tests/sim/test_lane_engine.py (1e-9 of the
trajectories' scale, 1e-8 relative for the metrics; measured over 0.2 s: see
the report of each case's largest difference below), with each run's own
gains, α (and so SOE terms), boundary layer, drive and bounds; and a run's
numbers do not depend on its batch.
"""

import numpy as np

import fosmc
from fosmc import Bounds, Drive, robots, scenarios
from fosmc.sim import Sensor
from fosmc.sim.batch import simulate_batch

from ._batch_helpers import assert_same_run, single

LANE_TRAJ_RTOL = 1e-9
LANE_METRIC_RTOL = 1e-8
ROBOT = robots.Puma560()
H, T_W = 0.2, 0.1
SC = scenarios.paper_case(2, H)
PERTURBED = ROBOT.perturbed(np.random.default_rng(3), 0.1)


def vectorised(monkeypatch) -> list:
    """Record, for every lane-engine batch, whether its tick was the vectorised one."""
    import fosmc.sim.batch as batch

    seen, run = [], batch.run_lanes

    def spy(*args):
        seen.append(args[6])
        return run(*args)

    monkeypatch.setattr(batch, "run_lanes", spy)
    return seen


def varied(ctrl):
    """Seven runs: other α (other SOE terms), gains, boundary layer, estimates, drives."""
    ctrls = [ctrl, ctrl.replace(alpha=0.6, delta4=80.0), ctrl.replace(alpha=0.97, phi=0.05),
             ctrl.replace(tol=1e-6, guard=1e-3), ctrl.replace(delta6=0.05, zeta1=0.6),
             ctrl.replace(alpha1=0.3, phi=0.2), ctrl.replace(delta1=9.0, beta1=0.6)]  # fmt: skip
    if hasattr(ctrl, "l_hat0"):
        ctrls[3] = ctrls[3].replace(l_hat0=(0.1, 0.0, 0.2), gamma2=0.05)
    drives = [Drive(), Drive(noise=(1e-4, 1e-3), seed=3),
              Drive(sensor=Sensor(resolution=2 * np.pi / 250_400)),
              Drive(50.0, Sensor(1e-5, "difference", 300.0), (1e-5, 0), seed=9, delay=1),
              Drive(tau_max=(40.0, 60.0, 30.0)), Drive(noise=(1e-4, 1e-3), seed=4),
              Drive()]  # fmt: skip
    return ctrls, drives


def check_varied_runs(ctrl, monkeypatch):
    ctrls, drives = varied(ctrl)
    plants = [ROBOT, PERTURBED, ROBOT, ROBOT, PERTURBED, ROBOT, ROBOT]
    noms = [ROBOT, ROBOT, PERTURBED, ROBOT, ROBOT, ROBOT, ROBOT]
    seen = vectorised(monkeypatch)
    batch = simulate_batch(ROBOT, ctrls, SC, plants=plants, nominal=noms, drives=drives,
                           trace=[1, 2, 5], t_w=T_W, engine="lanes")  # fmt: skip
    assert seen == [True]
    for b in range(7):
        res = single(plants[b], ctrls[b], SC, nominal=noms[b], drive=drives[b])
        assert_same_run(batch, b, res, T_W, trace=b in (1, 2, 5), traj_rtol=LANE_TRAJ_RTOL,
                        metric_rtol=LANE_METRIC_RTOL)  # fmt: skip


def check_a_diverging_member_and_the_control_period(ctrl):
    bounds = [Bounds(), Bounds(q=0.05), Bounds(tau=60.0), Bounds(q=np.inf, tau=np.inf)]
    ctrls = [ctrl, ctrl, ctrl.replace(alpha=0.7), ctrl.replace(delta4=1e5, delta5=1e5)]
    batch = simulate_batch(ROBOT, ctrls, SC, bounds=bounds, dt=1e-4, control_dt=1e-4,
                           trace=[0], t_w=T_W, engine="lanes")  # fmt: skip
    assert list(batch.diverged) == [False, True, True, True]
    for b in range(3):
        res = single(ROBOT, ctrls[b], SC, bounds=bounds[b], control_dt=1e-4)
        assert_same_run(batch, b, res, T_W, trace=b == 0, traj_rtol=LANE_TRAJ_RTOL,
                        metric_rtol=LANE_METRIC_RTOL)  # fmt: skip
    blown = single(ROBOT, ctrls[3], SC, bounds=bounds[3], control_dt=1e-4)
    assert blown.reason == batch.reason(3) and 0 < batch.time[3] <= blown.time


def check_batch_sizes(ctrl, B):
    sc = SC if B < 70 else scenarios.paper_case(2, 0.03)
    ctrls = [ctrl.replace(delta4=40.0 + 0.5 * b, alpha=0.6 + 0.3 * (b % 3) / 2) for b in range(B)]
    batch = simulate_batch(ROBOT, ctrls, sc, t_w=0.01, trace=[B - 1], engine="lanes")
    for b in sorted({0, B // 2, B - 1}):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], sc), 0.01, trace=b == B - 1,
                        traj_rtol=LANE_TRAJ_RTOL, metric_rtol=LANE_METRIC_RTOL)  # fmt: skip


def check_a_run_is_the_same_whatever_the_batch_around_it(ctrl):
    ctrls = [ctrl.replace(alpha=0.6 + 0.03 * b, phi=0.02 * (b % 3)) for b in range(11)]
    drives = [Drive(noise=(1e-4, 1e-3), seed=b) if b % 2 else Drive(
        sensor=Sensor(resolution=1e-5)) for b in range(11)]  # fmt: skip
    ctrls[4] = ctrls[5] = ctrls[6] = ctrl  # a group of runs that share their SOE terms
    whole = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=1, engine="lanes")
    again = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, threads=2, engine="lanes")
    for name in ("rms", "peak_tau", "chattering", "effort", "q", "qd", "tau", "adaptive"):
        np.testing.assert_array_equal(getattr(again, name), getattr(whole, name), name)
    for b in (0, 5, 10):  # alone, and in its group or the vector loop's remainder
        alone = simulate_batch(ROBOT, ctrls[b], SC, drives=drives[b], t_w=T_W, engine="lanes")
        assert alone.summary(0) == whole.summary(b)
        np.testing.assert_array_equal(alone.q[0], whole.q[b])
        np.testing.assert_array_equal(alone.adaptive[0], whole.adaptive[b])


def agreement(ctrl) -> tuple[float, float]:
    """The largest relative metric difference and trajectory difference (of the scale) of
    the paper run over 0.2 s against fosmc.simulate (for the report; not asserted)."""
    batch = simulate_batch(ROBOT, ctrl, SC, trace=[0], t_w=T_W, engine="lanes")
    res = fosmc.simulate(ROBOT, ctrl, SC)
    want, got = fosmc.metrics.summary(res, T_W), batch.summary(0)
    m = max(abs(got[k] - v) / abs(v) for k, v in want.items() if np.isfinite(v) and v != 0)
    tr = batch.traces[0]
    t = max(float(np.abs(getattr(tr, f) - getattr(res, f)).max() / np.abs(getattr(res, f)).max())
            for f in ("q", "qd", "tau"))  # fmt: skip
    return m, t
