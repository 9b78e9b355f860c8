"""Fixtures of the ROS 2 tests: a domain per test, DDS on the loopback, no surviving process.

Every process a test starts, and the test's own rclpy context, runs with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ``ROS_LOCALHOST_ONLY=1`` and a
``ROS_DOMAIN_ID`` of the test's own (:func:`fosmc.ros2.domain_id_for` of the
test's index and this process's id), set before rclpy initialises. The
processes are stopped at the end of the test, pass or fail (SIGINT, then
SIGKILL), and their output files closed.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from fosmc.ros2 import domain_id_for, localhost_environment
from fosmc.ros2.demo import node_command, stop

_INDEX = itertools.count()
TIMEOUT = 300.0  # s of wall time for anything to happen: generous, it is not what is tested


@pytest.fixture
def domain() -> int:
    """A ROS domain id of this test's own."""
    return domain_id_for(next(_INDEX))


@pytest.fixture
def ros_env(domain, tmp_path) -> dict:
    """The environment of the test's processes: DDS on the loopback, in the test's domain."""
    env = localhost_environment(domain)
    env.update(ROS_LOG_DIR=str(tmp_path / "ros-log"), PYTHONUNBUFFERED="1")
    return env


class Nodes:
    """Starts ``fosmc ros2`` nodes as child processes; :meth:`stop_all` stops every one."""

    def __init__(self, env: dict, folder) -> None:
        self.env, self.folder = env, folder
        self.procs: list[subprocess.Popen] = []
        self.logs: dict[subprocess.Popen, object] = {}

    def start(self, kind: str, **options) -> subprocess.Popen:
        path = self.folder / f"{kind}-{len(self.procs)}.log"
        log = open(path, "w+")
        p = subprocess.Popen(node_command(kind, options), env=self.env, stdin=subprocess.DEVNULL,
                             stdout=log, stderr=subprocess.STDOUT)  # fmt: skip
        p.log_path = path
        self.procs.append(p)
        self.logs[p] = log
        return p

    def output(self, p: subprocess.Popen) -> str:
        return p.log_path.read_text()

    def wait_for_line(self, p: subprocess.Popen, text: str, timeout: float = TIMEOUT) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            out = self.output(p)
            if text in out:
                return out
            if p.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"{text!r} not in the output of {p.args[4]}:\n{self.output(p)}")

    def wait(self, p: subprocess.Popen, timeout: float = TIMEOUT) -> int:
        try:
            return p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"{p.args[4]} did not stop:\n{self.output(p)}") from None

    def stop_all(self) -> None:
        stop(self.procs, grace=20.0)
        for log in self.logs.values():
            log.close()


@pytest.fixture
def nodes(ros_env, tmp_path):
    """A :class:`Nodes` whose processes end with the test."""
    n = Nodes(ros_env, tmp_path)
    yield n
    n.stop_all()


class Peer:
    """The test's own rclpy node, in a context of the test's domain."""

    def __init__(self, domain: int) -> None:
        from fosmc.ros2 import init_context
        from fosmc.ros2._ros import ros

        self.r = r = ros()
        self.ctx = init_context()
        assert self.ctx.get_domain_id() == domain
        self.node = r.rclpy.create_node("fosmc_test_peer", context=self.ctx)
        self.ex = r.executors.SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.commands: list[tuple[str, np.ndarray]] = []
        self.states: list = []

    def listen_commands(self, topic: str = "/effort_controller/commands") -> None:
        def got(msg) -> None:
            label = msg.layout.dim[0].label if msg.layout.dim else ""
            self.commands.append((label, np.array(msg.data)))

        self.node.create_subscription(self.r.Float64MultiArray, topic, got, self.r.RELIABLE)

    def listen_states(self, topic: str = "joint_states") -> None:
        self.node.create_subscription(self.r.JointState, topic, self.states.append,
                                      self.r.RELIABLE)  # fmt: skip

    def publisher(self, kind, topic: str, *, matched: bool = False):
        """A reliable publisher; with ``matched``, once a subscriber has been discovered.

        DDS drops what is published before discovery has matched the two ends, so a
        test that sends a few messages once (and no handshake) must wait for the match.
        """
        pub = self.node.create_publisher(kind, topic, self.r.RELIABLE)
        if matched:
            self.spin_until(lambda: pub.get_subscription_count() > 0)
            self.spin_for(0.2)  # the subscriber's side of the match too
        return pub

    def spin_until(self, cond, timeout: float = TIMEOUT) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                raise AssertionError("timed out waiting")
            self.ex.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


@pytest.fixture
def peer(domain, monkeypatch, ros_env):
    """The test's own node (rclpy reads the environment when its context is made)."""
    for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY", "ROS_DOMAIN_ID",
              "ROS_LOG_DIR"):  # fmt: skip
        monkeypatch.setenv(k, ros_env[k])
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    p = Peer(domain)
    yield p
    p.close()


def joint_state(r, names, q, qd, stamp_ns: int):
    """A sensor_msgs/JointState."""
    from fosmc.ros2._ros import to_stamp

    msg = r.JointState()
    to_stamp(stamp_ns, msg.header.stamp)
    msg.name = list(names)
    msg.position = [float(x) for x in q]
    msg.velocity = [float(x) for x in qd]
    return msg


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` still exists."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True
