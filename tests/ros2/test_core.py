"""The nodes' logic without a ROS graph: joint matching, trajectories, the plant and the loop."""

import numpy as np
import pytest

import fosmc
from fosmc import control, robots, scenarios
from fosmc.ros2 import (
    BadMessage,
    ControlLoop,
    JointMap,
    PlantModel,
    TrajectorySampler,
    domain_id_for,
    is_localhost,
    localhost_environment,
)
from fosmc.sim import Drive, Sensor

NAMES = ["a", "b", "c"]


def test_joints_are_matched_by_name_in_any_order_with_extra_joints():
    m = JointMap(NAMES)
    q, qd = m.read(["c", "gripper", "a", "b"], [3.0, 9.0, 1.0, 2.0], [30.0, 90.0, 10.0, 20.0])
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [10.0, 20.0, 30.0])
    q, _ = m.read(NAMES, [4.0, 5.0, 6.0], [0, 0, 0])  # another order: matched again
    np.testing.assert_array_equal(q, [4.0, 5.0, 6.0])


@pytest.mark.parametrize(
    ("names", "pos", "vel", "match"),
    [
        ([], [], [], "empty"),
        (["a", "b", "x"], [1, 2, 3], [0, 0, 0], "lacks 'c'"),
        (["a", "b"], [1, 2], [0, 0], "lacks 'c'"),
        (["a", "b", "c"], [1, 2], [0, 0, 0], "2 positions"),
        (["a", "b", "c"], [1, 2, 3], [], "0 velocities"),
        (["a", "b", "c", "a"], [1, 2, 3, 4], [0, 0, 0, 0], "named twice"),
        (["a", "b", "c"], [1, np.nan, 3], [0, 0, 0], "not finite for 'b'"),
        (["a", "b", "c"], [1, 2, 3], [0, 0, np.inf], "not finite for 'c'"),
    ],
)
def test_a_bad_joint_state_is_refused_with_a_reason(names, pos, vel, match):
    with pytest.raises(BadMessage, match=match):
        JointMap(NAMES).read(names, pos, vel)


def _poly(t):  # a quintic per joint, and its derivatives
    c = np.array([[0.1, -0.2, 0.3], [0.5, 0.1, -0.4], [0.2, 0.3, 0.1], [-0.1, 0.2, 0.05],
                  [0.03, -0.02, 0.01], [0.004, 0.001, -0.002]])  # fmt: skip
    p = sum(c[i] * t**i for i in range(6))
    v = sum(i * c[i] * t ** (i - 1) for i in range(1, 6))
    a = sum(i * (i - 1) * c[i] * t ** (i - 2) for i in range(2, 6))
    return p, v, a


@pytest.mark.parametrize("kind", ["quintic", "cubic", "linear"])
def test_a_trajectory_is_sampled_exactly_where_its_polynomial_is(kind):
    """Quintic points of a quintic give it exactly; cubic and linear their own orders."""
    times = np.linspace(0.0, 2.0, 5)
    pts = [_poly(t) for t in times]
    order = ["c", "a", "b"]  # the message's order; the sampler returns fosmc's
    perm = [2, 0, 1]
    P = [p[perm] for p, _, _ in pts]
    V = [v[perm] for _, v, _ in pts] if kind != "linear" else None
    A = [a[perm] for _, _, a in pts] if kind == "quintic" else None
    s = TrajectorySampler(order, times, P, V, A, names=NAMES, start=10.0)
    for t in np.linspace(0.01, 1.99, 17):
        q, qd, qdd = s.sample(10.0 + t)
        p, v, a = _poly(t)
        if kind == "quintic":
            np.testing.assert_allclose(q, p, atol=1e-12)
            np.testing.assert_allclose(qd, v, atol=1e-11)
            np.testing.assert_allclose(qdd, a, atol=1e-10)
        else:  # matches the points, and is continuous between them
            k = np.searchsorted(times, t) - 1
            h = times[k + 1] - times[k]
            assert np.all(np.abs(q - p) < (0.02 if kind == "cubic" else 0.2) * h)
    for t, (p, _, _) in zip(times, pts):
        np.testing.assert_allclose(s.sample(10.0 + t)[0], p, atol=1e-12)
    q, qd, qdd = s.sample(100.0)  # after the end: the last point, at rest
    np.testing.assert_allclose(q, pts[-1][0])
    assert not np.any(qd) and not np.any(qdd)
    np.testing.assert_allclose(s.sample(0.0)[0], pts[0][0])  # before the start: the first


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"joint_names": ["a", "b"]}, "lacks joints"),
        ({"times": [0.0, 0.0]}, "increase"),
        ({"positions": [[0, 0, 0], [0, 0]]}, "different lengths|shape"),
        ({"positions": [[0, 0, 0], [0, np.nan, 0]]}, "not finite"),
    ],
)
def test_a_bad_trajectory_is_refused(kw, match):
    args = {"joint_names": NAMES, "times": [0.0, 1.0], "positions": [[0, 0, 0], [1, 1, 1]]}
    args.update(kw)
    with pytest.raises(BadMessage, match=match):
        TrajectorySampler(args["joint_names"], args["times"], args["positions"], names=NAMES)


def _loop(robot, ctrl, sc, sensor=None, noise=(0.0, 0.0), tau_max=np.inf):
    """The nodes' loop, in one process: PlantModel and ControlLoop, one period at a time."""
    n_ticks = round(sc.horizon / 1e-3)
    pm = PlantModel(robot, sc, 1e-4, 1e-3, tau_max, sensor, noise, seed=3)
    cl = ControlLoop(ctrl, robot, 1e-3, sc.horizon, tau_max=tau_max, scenario=sc,
                     record=n_ticks)  # fmt: skip
    Q = [pm.q.copy()]
    for _ in range(n_ticks):
        q, qd = pm.measure()
        pm.advance(cl.command(pm.time, q, qd))
        Q.append(pm.q.copy())
    return np.array(Q), cl


@pytest.mark.parametrize(
    ("sensor", "noise", "tau_max"),
    [
        (None, (0.0, 0.0), np.inf),
        (Sensor(1e-4, "difference", 200.0), (1e-5, 0.0), 30.0),  # the drive's model
    ],
)
def test_the_nodes_loop_is_the_simulator(sensor, noise, tau_max):
    """PlantModel + ControlLoop = fosmc.simulate, with the same sensor, noise and limits."""
    robot, ctrl, sc = robots.Puma560(), control.AFoFxNTSM.paper(), scenarios.paper_case(2, 0.1)
    Q, cl = _loop(robot, ctrl, sc, sensor, noise, tau_max)
    drive = Drive(tau_max=tau_max, sensor=sensor, noise=noise, seed=3)
    ref = fosmc.simulate(robot, ctrl, sc, dt=1e-4, control_dt=1e-3, drive=drive)
    assert np.max(np.abs(Q - ref.q[::10])) <= 1e-12
    assert np.ptp(ref.q) > 0.1
    res = cl.record.result(cl.settings())
    np.testing.assert_allclose(
        res.tau, ref.tau[:-1:10], rtol=0, atol=1e-9 * np.max(np.abs(ref.tau))
    )
    if np.isfinite(tau_max):
        assert np.max(np.abs(ref.tau)) == tau_max  # the clamp was active


def test_the_safe_command_and_the_clamp():
    robot = robots.Puma560()
    cl = ControlLoop(control.AFoFxNTSM.paper(), robot, 1e-3, 1.0, tau_max=[1.0, 2.0, 3.0],
                     on_stale="hold")  # fmt: skip
    tau = cl.command(0.0, np.full(3, 0.5), np.zeros(3))  # holds q(0): no error yet
    assert np.all(np.abs(tau) <= [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(cl.safe(), tau)  # hold: the last torque
    cl.on_stale = "zero"
    assert not np.any(cl.safe()) and not np.any(cl.applied)  # zero; the law is told so
    assert cl.stamp(5) == "new" and cl.stamp(5) == "repeat" and cl.stamp(4) == "back"


def test_localhost_environment_and_domain_ids():
    env = localhost_environment(7, {"ROS_STATIC_PEERS": "10.0.0.1", "PATH": "/bin"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["ROS_LOCALHOST_ONLY"] == "1" and env["ROS_DOMAIN_ID"] == "7"
    assert "ROS_STATIC_PEERS" not in env and env["PATH"] == "/bin" and is_localhost(env)
    assert not is_localhost({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    ids = {domain_id_for(i, pid=1234) for i in range(101)}
    assert len(ids) == 101 and min(ids) >= 1 and max(ids) <= 101
    with pytest.raises(ValueError, match="domain_id"):
        localhost_environment(0)
