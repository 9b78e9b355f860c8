"""URDF robots: the compiled tree core against Pinocchio and DHRobot; bad files; a 6-DOF loop."""

import numpy as np
import pytest

import fosmc
from fosmc import control, metrics, robots, scenarios
from tests._tiers import every_controller

pin = pytest.importorskip("pinocchio")


def _ur5():
    try:
        return robots.URDFRobot.from_urdf(robots.example_urdf("ur5"))
    except FileNotFoundError:
        pytest.skip("example-robot-data is not installed")


def _puma():
    return robots.URDFRobot.from_urdf(robots.example_urdf("puma560"),
                                      armature=robots.puma560_corke(6).armature)  # fmt: skip


@pytest.mark.parametrize("make", [_ur5, _puma], ids=["ur5", "puma560"])
def test_against_pinocchio(make):
    robot = make()
    model = robot._pin_model
    data = model.createData()
    n = robot.n_dof
    rng = np.random.default_rng(8)
    for _ in range(20):
        q, qd, tau = rng.uniform(-np.pi, np.pi, (3, n))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(robot.mass_matrix(q), M, atol=1e-10)
        np.testing.assert_allclose(robot.gravity(q), pin.computeGeneralizedGravity(model, data, q),
                                   atol=1e-10)  # fmt: skip
        cqd = robot.inverse_dynamics(q, qd, np.zeros(n)) - robot.gravity(q)
        C = pin.computeCoriolisMatrix(model, data, q, qd)
        np.testing.assert_allclose(cqd, C @ qd, atol=1e-10)
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau),
                                   pin.aba(model, data, q, qd, tau), atol=1e-10)  # fmt: skip


def test_puma_urdf_equals_dh_model():
    u, dh = _puma(), robots.puma560_corke(6)
    rng = np.random.default_rng(9)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 6))
        np.testing.assert_allclose(u.mass_matrix(q), dh.mass_matrix(q), atol=1e-10)
        np.testing.assert_allclose(u.inverse_dynamics(q, qd, qdd), dh.inverse_dynamics(q, qd, qdd),
                                   atol=1e-10)  # fmt: skip


def test_locked_joints_keep_their_mass():
    """Locking the PUMA wrist at 0 in the URDF gives the locked 3-DOF DH model."""
    u = robots.URDFRobot.from_urdf(robots.example_urdf("puma560"),
                                   joints=["joint1", "joint2", "joint3"],
                                   armature=robots.puma560_corke(3).armature)  # fmt: skip
    dh = robots.puma560_corke(3)
    q, qd, qdd = np.random.default_rng(1).normal(size=(3, 3))
    np.testing.assert_allclose(u.inverse_dynamics(q, qd, qdd), dh.inverse_dynamics(q, qd, qdd),
                               atol=1e-10)  # fmt: skip


@pytest.mark.parametrize("make", [_ur5, _puma], ids=["ur5", "puma560"])
def test_physics_properties(make):
    robot = make()
    n = robot.n_dof
    rng = np.random.default_rng(10)
    h = 1e-6
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, (2, n))
        M = robot.mass_matrix(q)
        assert np.linalg.eigvalsh(M).min() > 0 and np.allclose(M, M.T, atol=1e-13)
        Md = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        S = Md - 2 * robot.coriolis_matrix(q, qd)
        np.testing.assert_allclose(S, -S.T, atol=1e-6)
        grad = [(robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(n)]  # fmt: skip
        np.testing.assert_allclose(robot.gravity(q), grad, atol=1e-6)


def test_six_dof_closed_loop_tracks():
    """AFoFxNTSM on the UR5, 10 s of a joint sinusoid: RMS < 0.01 rad per joint
    (measured 0.0062-0.0063), |ε| < 1e-3 rad after 2 s."""
    robot = _ur5()
    sc = scenarios.joint_sinusoid(6, horizon=10.0, center=[0, -1.2, 1.2, -1.5, -1.5, 0])
    res = fosmc.simulate(robot, control.AFoFxNTSM.paper(), sc)
    assert np.all(metrics.rms(res) < 0.01)
    assert np.all(np.abs(res.error[res.time > 2.0]) < 1e-3)


def _write(tmp_path, text):
    p = tmp_path / "arm.urdf"
    p.write_text(text)
    return p


LINK = (
    '<link name="{n}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>'
    '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)
JOINT = (
    '<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (None, "no such file"),
        ("<robot name='x'><link name='a'>", "malformed XML"),
        ("<robot name='x'><link name='a'/><link name='b'/>"
         + JOINT.format(n="j1", t="revolute", p="a", c="b") + "</robot>",
         "link 'b' .* has no <inertial>"),
        ("<robot name='x'><link name='a'/>" + LINK.format(n="b")
         + JOINT.format(n="j1", t="prismatic", p="a", c="b") + "</robot>",
         "joint 'j1' of type 'prismatic' is not supported"),
    ],
)  # fmt: skip
def test_bad_urdf(tmp_path, text, match):
    path = tmp_path / "missing.urdf" if text is None else _write(tmp_path, text)
    with pytest.raises(robots.URDFError, match=match) as info:
        robots.URDFRobot.from_urdf(path, joints=["j1"] if text and "prismatic" in text else None)
    assert str(path) in str(info.value)


def test_unknown_joint_name(tmp_path):
    path = _write(tmp_path, "<robot name='x'><link name='a'/>" + LINK.format(n="b")
                  + JOINT.format(n="j1", t="revolute", p="a", c="b") + "</robot>")  # fmt: skip
    with pytest.raises(
        robots.URDFError, match=r"unknown joint 'elbow' in joints=; the file has j1"
    ):
        robots.URDFRobot.from_urdf(path, joints=["elbow"])
    ok = robots.URDFRobot.from_urdf(path)
    assert ok.n_dof == 1 and ok.joint_names == ["j1"]


@pytest.mark.parametrize("name", every_controller(control.available()))
def test_every_controller_runs_on_a_six_dof_arm(name):
    """No controller assumes 3 joints. On the UR5 (1 s of a joint sinusoid) all
    but ATDENTSM track at their PUMA gains: RMS < 0.05 rad. ATDENTSM runs with a
    single M̄ for all joints and its untuned defaults, but TDE needs M̄ and gains
    for each arm: we only assert that it runs and stays finite."""
    robot = _ur5()
    ctrl = control.get(name).paper()
    if name == "ATDENTSM":
        ctrl = control.ATDENTSM(mbar=(0.0086,))
    res = fosmc.simulate(robot, ctrl, scenarios.joint_sinusoid(6, horizon=1.0))
    assert res.q.shape[1] == 6 and np.all(np.isfinite(res.tau))
    if name != "ATDENTSM":
        assert np.all(metrics.rms(res) < 0.05)


def test_compare_and_sweep_on_a_urdf_robot(tmp_path):
    from fosmc.experiments import compare
    from fosmc.experiments.runs import Executor
    from fosmc.experiments.sweep import Sweep, read_rows, run_sweep

    robot = _ur5()
    rows, _ = compare(horizon=0.5, robot=robot, names=["AFoFxNTSM", "ComputedTorquePD"])
    assert [len(r.rms) for r in rows] == [6, 6] and all(r.status == "ok" for r in rows)
    sw = Sweep(controller="ComputedTorquePD", robot="ur5", runs=2, horizon=0.3, perturbation=0.2)
    run_sweep(sw, tmp_path, executor=Executor(scheduler="serial"))
    got = read_rows(tmp_path)
    assert [r["status"] for r in got] == ["ok", "ok"] and "rms.q6" in got[0]
    assert got[0]["rms.q1"] != got[1]["rms.q1"]
