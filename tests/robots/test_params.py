"""Each robot's parameter packing round-trips: pack, unpack, the same robot, the same kernel."""

import numpy as np
import pytest
from numba import njit

from fosmc.robots import Puma560, TwoLinkPlanar, URDFRobot, puma560, two_link

from .conftest import ROBOTS


@njit
def _mass_bias(mass_bias, params, Q, QD):
    m, n = Q.shape
    Ms, hs = np.empty((m, n, n)), np.empty((m, n))
    M, h = np.empty((n, n)), np.empty(n)
    for i in range(m):
        mass_bias(params, Q[i], QD[i], M, h)
        Ms[i] = M
        hs[i] = h
    return Ms, hs


def _same_kernel(a, b, seed=0):
    """The two kernels have bit-identical params, and M and h at 100 random states."""
    ka, kb = a.kernel(), b.kernel()
    assert ka.mass_bias is kb.mass_bias and ka.forward is kb.forward and ka.n_dof == kb.n_dof
    assert ka.params.dtype == kb.params.dtype and ka.params.tobytes() == kb.params.tobytes()
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-np.pi, np.pi, (100, a.n_dof))
    QD = rng.normal(size=(100, a.n_dof)) * 3
    (Ma, ha), (Mb, hb) = (
        _mass_bias(ka.mass_bias, ka.params, Q, QD),
        _mass_bias(kb.mass_bias, kb.params, Q, QD),
    )
    assert Ma.tobytes() == Mb.tobytes() and ha.tobytes() == hb.tobytes()


def _with_friction(robot):
    robot.viscous[:] = np.linspace(0.5, 2.0, robot.n_dof)
    robot.coulomb[:] = np.linspace(0.1, 0.4, robot.n_dof)
    return robot


def test_akb_round_trip():
    rng = np.random.default_rng(3)
    robot = Puma560(Puma560().inertia_constants * rng.uniform(0.9, 1.1, 23),
                    [1.0, 4.0, 0.8], [-30.0, -8.0, 1.0, 0.2, -0.03],
                    viscous=[1.0, 2.0, 3.0], coulomb=[0.5, 0.2, 0.3])  # fmt: skip
    p = robot.kernel().params
    assert p.shape == (puma560.P_SIZE,)
    back = Puma560.from_params(p)
    for name in ("inertia_constants", "motor_inertia", "gravity_terms", "viscous", "coulomb"):
        assert getattr(back, name).tobytes() == getattr(robot, name).tobytes(), name
    _same_kernel(robot, back)
    # the named offsets are those of the blocks
    assert p[puma560.P_MOTOR : puma560.P_GRAVITY].tolist() == [1.0, 4.0, 0.8]
    assert p[puma560.P_COULOMB :].tolist() == [0.5, 0.2, 0.3]


def test_two_link_round_trip():
    robot = TwoLinkPlanar(1.3, 0.7, 0.9, 0.6, lc1=0.4, I2=0.05, g=9.7, viscous=[0.1, 0.2],
                          coulomb=[0.3, 0.05])  # fmt: skip
    p = robot.kernel().params
    assert p.shape == (two_link.P_SIZE,)
    back = TwoLinkPlanar.from_params(p)
    for name in ("m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2", "g", "_t1", "_t2", "_t3"):
        assert getattr(back, name) == getattr(robot, name), name
    _same_kernel(robot, back)


@pytest.mark.parametrize("name", ["puma_urdf", "puma_corke_3", "puma_corke_6", "planar_dh"])
def test_tree_round_trip(name):
    """A URDF or DH arm's params are those of its joint tree; URDFRobot.from_params rebuilds it."""
    robot = _with_friction(ROBOTS[name]())
    back = URDFRobot.from_params(robot.kernel().params)
    assert back.n_dof == robot.n_dof and back.joint_names[0] == "joint1"
    _same_kernel(robot, back)
    again = URDFRobot.from_params(back.kernel().params, back.joint_names, "again")
    _same_kernel(back, again)


def test_unpack_refuses_a_vector_of_another_layout():
    with pytest.raises(ValueError, match=r"shape \(37,\)"):
        Puma560.from_params(np.zeros(36))
    with pytest.raises(ValueError, match=r"shape \(18,\)"):
        TwoLinkPlanar.from_params(np.zeros(10))
    p = ROBOTS["planar_dh"]().kernel().params
    with pytest.raises(ValueError, match="must hold"):
        URDFRobot.from_params(p[:-1])
    with pytest.raises(ValueError, match="number of joints"):
        URDFRobot.from_params(np.r_[0.5, p[1:]])
