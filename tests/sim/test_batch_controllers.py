"""Every registered controller: each run of a batch equals fosmc.simulate of its settings.

Slow: each controller compiles a batch loop of its own (14-24 s cold on 2 shared
cores). Measured over 2 s of Case 2 (control_dt = 1e-3): the trajectories are
bitwise those of fosmc.simulate for every law; the metrics agree to <= 5.2e-14
relative (NumPy sums pairwise where the batch sums in time order); the bound
tested is 1e-12 (tests/sim/_batch_helpers.py).
"""

import dataclasses

import pytest
from numba import njit

from fosmc import Bounds, Drive, control, robots, scenarios
from fosmc.law import ControllerKernel
from fosmc.sim import Sensor
from fosmc.sim.batch import simulate_batch

from ._batch_helpers import assert_same_run, single

ROBOT = robots.Puma560()
H, T_W = 0.4, 0.2
SC = scenarios.paper_case(2, H)


def _variant(ctrl):
    """The controller with its first open-ended positive gain raised by 20 %."""
    for f in dataclasses.fields(ctrl):
        lo, hi, *_ = ctrl.RANGES.get(f.name, (None, 1, 0, 0))
        if lo == 0.0 and hi is None and getattr(ctrl, f.name) > 0:
            return ctrl.replace(**{f.name: getattr(ctrl, f.name) * 1.2})
    return ctrl


@pytest.mark.slow
@pytest.mark.parametrize("name", control.available())
def test_every_controller_equals_simulate(name):
    c = control.get(name).paper()
    ctrls = [c, _variant(c), c, c, c]
    drives = [Drive(), Drive(), Drive(noise=(1e-4, 1e-3), seed=4),
              Drive(tau_max=(60.0, 90.0, 40.0), delay=1,
                    sensor=Sensor(1e-5, "difference", 200.0)), Drive()]  # fmt: skip
    bounds = [Bounds()] * 4 + [Bounds(q=0.1)]  # the last one diverges
    batch = simulate_batch(ROBOT, ctrls, SC, drives=drives, bounds=bounds, trace=[0, 3],
                           t_w=T_W, engine="runs")  # fmt: skip
    assert batch.diverged[4]
    for b in range(5):
        res = single(ROBOT, ctrls[b], SC, drive=drives[b], bounds=bounds[b])
        assert_same_run(batch, b, res, T_W, trace=b in (0, 3))


@pytest.mark.slow
def test_plant_step_equal_to_the_control_period():
    c = control.AFoFxNTSM.paper()
    ctrls = [c, c.replace(alpha=0.8), c.replace(delta4=30.0)]
    batch = simulate_batch(ROBOT, ctrls, SC, dt=1e-4, control_dt=1e-4, t_w=T_W, trace=[2],
                           engine="runs")  # fmt: skip
    for b in range(3):
        res = single(ROBOT, ctrls[b], SC, dt=1e-4, control_dt=1e-4)
        assert_same_run(batch, b, res, T_W, trace=b == 2)


@njit
def _users_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """A user's computed-torque PD, which allocates (the loop calls it, not inlined)."""
    for i in range(q.shape[0]):
        s[i] = qd[i] - qdr[i]
    tau[:] = M @ (qddr - g.kd * (qd - qdr) - g.kp * (q - qr)) + h


@dataclasses.dataclass(frozen=True)
class _UsersPD(control.ComputedTorquePD):
    def lower(self, n_dof, control_dt, horizon):
        k = super().lower(n_dof, control_dt, horizon)
        return ControllerKernel(_users_law, k.gains, k.ops, k.adapt)


@pytest.mark.slow
def test_a_users_own_law_compiled_in_memory():
    c = _UsersPD()
    ctrls = [c, c.replace(kp=c.kp * 2), c]
    drives = [Drive(), Drive(), Drive(noise=(1e-4, 1e-3), seed=3)]
    batch = simulate_batch(ROBOT, ctrls, SC, drives=drives, t_w=T_W, trace=[1], engine="runs")
    for b in range(3):
        res = single(ROBOT, ctrls[b], SC, drive=drives[b])
        assert_same_run(batch, b, res, T_W, trace=b == 1)


# The lane engine (engine="lanes"): its sines are fosmc._lane_math's, so a run equals the
# single run to rounding (tests/sim/test_lane_engine.py). Over a short horizon, before any
# law's chattering can amplify rounding (ATDENTSM's paper gains do from ~0.08 s on, to the
# percent level by 0.6 s: docs/speed.md), every law is checked to LANE_*_RTOL.
H_LANES, T_W_LANES = 0.05, 0.02
SC_LANES = scenarios.paper_case(2, H_LANES)


@pytest.mark.slow
@pytest.mark.parametrize("name", control.available())
def test_every_controller_on_the_lane_engine_equals_simulate(name):
    from .test_lane_engine import LANE_METRIC_RTOL, LANE_TRAJ_RTOL

    c = control.get(name).paper()
    ctrls = [c, _variant(c), c, c]
    real = Drive(tau_max=(60.0, 90.0, 40.0), delay=1, sensor=Sensor(1e-5, "difference", 200.0))
    drives = [Drive(), Drive(), real, Drive()]
    bounds = [Bounds()] * 3 + [Bounds(q=0.1)]
    batch = simulate_batch(ROBOT, ctrls, SC_LANES, drives=drives, bounds=bounds, trace=[0, 2],
                           t_w=T_W_LANES, engine="lanes")  # fmt: skip
    for b in range(4):
        res = single(ROBOT, ctrls[b], SC_LANES, drive=drives[b], bounds=bounds[b])
        assert_same_run(batch, b, res, T_W_LANES, trace=b in (0, 2), traj_rtol=LANE_TRAJ_RTOL,
                        metric_rtol=LANE_METRIC_RTOL)  # fmt: skip


@pytest.mark.slow
def test_a_users_own_law_on_the_lane_engine():
    from .test_lane_engine import LANE_METRIC_RTOL, LANE_TRAJ_RTOL

    c = _UsersPD()
    ctrls = [c, c.replace(kp=c.kp * 2), c]
    batch = simulate_batch(ROBOT, ctrls, SC, t_w=T_W, trace=[1], engine="lanes")
    for b in range(3):
        assert_same_run(batch, b, single(ROBOT, ctrls[b], SC), T_W, trace=b == 1,
                        traj_rtol=LANE_TRAJ_RTOL, metric_rtol=LANE_METRIC_RTOL)  # fmt: skip
