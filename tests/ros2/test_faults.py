"""Faults over real DDS (loopback, a domain per test): refused, logged, and the node goes on.

The node under test runs as a child process; the test's own node (``peer``) plays
the other side, so that it can send what a healthy node never would.
"""

import signal

import numpy as np
import pytest

from fosmc import control, robots, scenarios
from fosmc.ros2 import ControlLoop

from .conftest import TIMEOUT, joint_state

NAMES = ["joint1", "joint2", "joint3"]  # the AKB PUMA 560's, by default
MS = 1_000_000  # ns
Q0 = np.full(3, -0.2)


def _expected(states):
    """The commands a fresh controller gives to (t, q, q̇) in turn (the node's own loop)."""
    sc = scenarios.paper_case(2, 20.0)
    cl = ControlLoop(control.AFoFxNTSM.paper(), robots.Puma560(), 1e-3, 20.0, scenario=sc)
    return [cl.command(t, np.asarray(q, float), np.asarray(qd, float)) for t, q, qd in states]


def _handshake(peer, pub, stamp_ns, q):
    """Send the state until the controller answers it (discovery done); return the answer."""
    msg = joint_state(peer.r, NAMES, q, np.zeros(3), stamp_ns)
    label = f"effort@{stamp_ns}"

    def answered() -> bool:
        pub.publish(msg)
        peer.spin_for(0.05)
        return any(lab == label for lab, _ in peer.commands)

    peer.spin_until(answered)
    return next(c for lab, c in peer.commands if lab == label)


def _answer(peer, stamp_ns):
    label = f"effort@{stamp_ns}"
    peer.spin_until(lambda: any(lab == label for lab, _ in peer.commands))
    return next(c for lab, c in peer.commands if lab == label)


def test_bad_joint_states_are_refused_and_logged_and_the_node_goes_on(nodes, peer):
    c = nodes.start("controller")  # lock-step: one command per new state
    peer.listen_commands()
    pub = peer.publisher(peer.r.JointState, "joint_states")
    first = _handshake(peer, pub, 1 * MS, Q0)
    bad = [
        (["joint1", "joint2", "elbow"], [0.1, 0.2, 0.3], [0, 0, 0]),  # a wrong name
        (["joint1", "joint2"], [0.1, 0.2], [0, 0]),  # too few joints
        (NAMES, [0.1, 0.2], [0, 0, 0]),  # counts that disagree
        (NAMES, [0.1, float("nan"), 0.3], [0, 0, 0]),  # a NaN
        ([], [], []),  # empty
        (["joint1", "joint2", "joint3", "joint1"], [0.1, 0.2, 0.3, 0.4], [0, 0, 0, 0]),
    ]
    for i, (names, q, qd) in enumerate(bad):
        msg = joint_state(peer.r, [], [], [], (2 + i) * MS)
        msg.name, msg.position, msg.velocity = names, [float(x) for x in q], [float(x) for x in qd]
        pub.publish(msg)
    q = np.array([-0.19, -0.21, -0.2])
    good = joint_state(peer.r, ["joint3", "joint1", "joint2"], q[[2, 0, 1]], np.zeros(3), 9 * MS)
    pub.publish(good)  # another order: matched by name
    second = _answer(peer, 9 * MS)
    out = nodes.wait_for_line(c, "(6 so far)")
    for why in ("lacks 'joint3'", "2 positions", "not finite for 'joint2'", "empty",
                "named twice"):  # fmt: skip
        assert why in out, why
    assert not any(lab.endswith(f"@{(2 + i) * MS}") for lab, _ in peer.commands for i in range(6))
    want = _expected([(0.001, Q0, np.zeros(3)), (0.009, q, np.zeros(3))])
    np.testing.assert_allclose(first, want[0], rtol=1e-12)
    np.testing.assert_allclose(second, want[1], rtol=1e-12)  # the refused ones did not count
    assert c.poll() is None  # still running


def test_a_plant_restart_resets_the_controller(nodes, peer):
    """A state stamped earlier than the last (the plant's clock started over): a fresh law."""
    c = nodes.start("controller")
    peer.listen_commands()
    pub = peer.publisher(peer.r.JointState, "joint_states")
    states = [(0, Q0), (1 * MS, Q0 + 0.01), (2 * MS, Q0 + 0.02)]
    first = _handshake(peer, pub, *states[0])
    answers = []
    for ns, q in states[1:]:
        pub.publish(joint_state(peer.r, NAMES, q, np.zeros(3), ns))
        answers.append(_answer(peer, ns))
    before = len(peer.commands)
    pub.publish(joint_state(peer.r, NAMES, Q0, np.zeros(3), 0))  # the restarted plant's t = 0
    peer.spin_until(lambda: len(peer.commands) > before)
    again = peer.commands[before][1]
    nodes.wait_for_line(c, "jumped back by 0.002 s")
    np.testing.assert_array_equal(again, first)  # bit for bit: the law started over
    n = len(peer.commands)
    pub.publish(joint_state(peer.r, NAMES, Q0 + 0.01, np.zeros(3), 1 * MS))
    peer.spin_until(lambda: any(lab == f"effort@{MS}" for lab, _ in peer.commands[n:]))
    np.testing.assert_array_equal(peer.commands[-1][1], answers[0])  # and goes on as before


def test_a_stale_state_gives_zero_torque_then_control_resumes(nodes, peer):
    c = nodes.start("controller", mode="wall", rate=200.0, stale_timeout=0.2)
    peer.listen_commands()
    pub = peer.publisher(peer.r.JointState, "joint_states")
    clock = peer.node.get_clock()

    def publish_for(seconds):
        n0 = len(peer.commands)
        for _ in range(round(seconds / 0.01)):
            pub.publish(joint_state(peer.r, NAMES, Q0, np.zeros(3), clock.now().nanoseconds))
            peer.spin_for(0.01)
        return n0

    nodes.wait_for_line(c, "no joint state yet: sending the safe command (zero)")
    peer.spin_until(lambda: len(peer.commands) > 0)
    assert not np.any(peer.commands[-1][1])  # before any state: zero
    publish_for(0.3)
    peer.spin_until(lambda: np.any(peer.commands[-1][1]))  # controlling
    nodes.wait_for_line(c, "joint states are back: control resumes")
    n0 = len(peer.commands)
    peer.spin_until(lambda: len(peer.commands) > n0 + 100)  # 0.5 s at 200 Hz, no states
    nodes.wait_for_line(c, "s: sending the safe command (zero)")
    assert not np.any(peer.commands[-1][1])  # stale: zero torque
    n1 = publish_for(0.5)
    assert any(np.any(tau) for _, tau in peer.commands[n1:])  # recovered
    out = nodes.wait_for_line(c, "control resumes")
    assert out.count("control resumes") == 2 and c.poll() is None


@pytest.mark.slow  # 6 s (the plant compiles its RK4); in .ci/run's slow step
def test_bad_commands_are_refused_by_the_plant_which_goes_on(nodes, peer):
    p = nodes.start("plant", horizon=0.01)  # lock-step: waits for the command for t = 0
    peer.listen_states()
    peer.spin_until(lambda: len(peer.states) > 0)
    assert list(peer.states[0].name) == NAMES and peer.states[0].header.stamp.sec == 0
    pub = peer.publisher(peer.r.Float64MultiArray, "/effort_controller/commands", matched=True)
    for data in ([1.0, 2.0], [1.0, float("nan"), 0.0], []):
        pub.publish(peer.r.Float64MultiArray(data=data))
    out = nodes.wait_for_line(p, "(3 so far)")
    assert "2 values for 3 joints" in out and "not finite" in out and "0 values" in out
    assert all(s.header.stamp.nanosec == 0 for s in peer.states)  # it did not advance
    pub.publish(peer.r.Float64MultiArray(data=[0.0, 0.0, 0.0]))  # untagged: taken
    peer.spin_until(lambda: any(s.header.stamp.nanosec == MS for s in peer.states))
    assert p.poll() is None


def test_ctrl_c_stops_both_nodes_cleanly(nodes, peer, tmp_path):
    """A wall-clock closed loop; SIGINT: status 0, a last zero command, the records written."""
    peer.listen_commands()
    rec, timing = tmp_path / "c.npz", tmp_path / "t.npz"
    c = nodes.start("controller", mode="wall", record=rec, timing_record=timing, limits=50.0)
    p = nodes.start("plant", mode="wall", horizon=60.0, limits=50.0)
    nodes.wait_for_line(c, "control resumes")
    peer.spin_until(lambda: sum(bool(np.any(tau)) for _, tau in peer.commands) > 100)
    for proc in (c, p):
        proc.send_signal(signal.SIGINT)
    assert nodes.wait(c, TIMEOUT) == 0 and nodes.wait(p, TIMEOUT) == 0
    peer.spin_until(lambda: peer.commands[-1][0] == "effort@stop")
    assert not np.any(peer.commands[-1][1])  # the controller's last word: zero torque
    for proc, line in ((c, "stopped after"), (p, "stopped at t =")):
        out = nodes.output(proc)
        assert line in out and "Traceback" not in out, out
    import fosmc

    res = fosmc.sim.load(rec)
    assert res.q.shape[0] > 50
    t = np.load(timing)["timing"]
    assert t.shape[0] > 50 and np.all(t[:, 2] >= t[:, 0])


@pytest.mark.slow  # in .ci/run's slow step
def test_sigterm_stops_a_node_cleanly_too(nodes):
    c = nodes.start("controller", mode="wall")
    nodes.wait_for_line(c, "no joint state yet")
    c.send_signal(signal.SIGTERM)
    assert nodes.wait(c) == 0
    assert "Traceback" not in nodes.output(c)


def test_a_record_that_could_not_be_written_is_refused_at_the_start(peer, tmp_path):
    """The records are written when a node stops: a bad name would lose the run only then."""
    from fosmc.ros2.controller import ControllerNode
    from fosmc.ros2.plant import PlantNode

    missing = str(tmp_path / "no such folder" / "run.npz")
    with pytest.raises(OSError, match=r"parameter record .*does not exist"):
        ControllerNode(peer.ctx, {"record": missing})
    with pytest.raises(ValueError, match=r"parameter timing_record .*must be one of \.npz"):
        ControllerNode(peer.ctx, {"timing_record": str(tmp_path / "timing.txt")})
    with pytest.raises(OSError, match=r"parameter record .*is a folder"):
        PlantNode(peer.ctx, {"record": str(tmp_path)})
