"""The compiled kernels equal the Python API, and compose inside compiled callers."""

import numpy as np
from numba import njit

from fosmc import robots
from fosmc.robots import kernels

from .conftest import ROBOTS


@njit
def _call(mass_bias, params, q, qd, tau):
    n = q.shape[0]
    M, h, L, qdd = np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n)
    kernels.forward_dynamics(mass_bias, params, q, qd, tau, M, h, L, qdd)
    mass_bias(params, q, qd, M, h)
    return M, h, qdd


def test_kernel_matches_python_api(robot):
    k = robot.kernel()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd, tau = rng.normal(size=(3, robot.n_dof))
        M, h, qdd = _call(k.mass_bias, k.params, q, qd, tau)
        np.testing.assert_allclose(M, robot.mass_matrix(q), rtol=1e-13, atol=1e-13)
        z = np.zeros(robot.n_dof)
        np.testing.assert_allclose(h, robot.inverse_dynamics(q, qd, z), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(qdd, robot.forward_dynamics(q, qd, tau), rtol=1e-9, atol=1e-10)


def test_kernel_carries_friction():
    robot = ROBOTS["puma_akb"]()
    robot.viscous[:] = [1.0, 2.0, 3.0]
    robot.coulomb[:] = [0.5, 0.5, 0.5]
    k = robot.kernel()
    q, qd = np.array([0.1, 0.2, 0.3]), np.array([1.0, -1.0, 0.0])
    _, h, _ = _call(k.mass_bias, k.params, q, qd, np.zeros(3))
    np.testing.assert_allclose(h, robot.inverse_dynamics(q, qd, np.zeros(3)), rtol=1e-13)


def test_dh_kernel_with_joint_offsets():
    """The tree lowering of a DH arm keeps the joint offsets (θ = q + offset)."""
    import dataclasses

    base = robots.puma560_corke(6)
    links = [dataclasses.replace(lk, offset=0.3 * (i + 1)) for i, lk in enumerate(base.links)]
    robot = robots.DHRobot(links)
    k = robot.kernel()
    q, qd, tau = np.random.default_rng(4).normal(size=(3, 6))
    M, h, qdd = _call(k.mass_bias, k.params, q, qd, tau)
    np.testing.assert_allclose(M, robot.mass_matrix(q), atol=1e-12)
    np.testing.assert_allclose(h, robot.inverse_dynamics(q, qd, np.zeros(6)), atol=1e-11)
    np.testing.assert_allclose(qdd, robot.forward_dynamics(q, qd, tau), atol=1e-9)


@njit
def _forward(fwd, mass_bias, params, q, qd, tau):
    n = q.shape[0]
    M, h, L, qdd = np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n)
    fwd(mass_bias, params, q, qd, tau, M, h, L, qdd)
    return qdd


def test_fused_akb_forward_dynamics_equals_the_generic_one():
    """The AKB forward dynamics with M and h in registers equals M⁻¹(τ - h), friction on."""
    robot = robots.Puma560(viscous=[1.0, 2.0, 3.0], coulomb=[0.5, 0.2, 0.3])
    k = robot.kernel()
    assert k.forward_dynamics() is kernels.akb_forward_dynamics
    rng = np.random.default_rng(11)
    for _ in range(50):
        q, qd = rng.uniform(-np.pi, np.pi, (2, 3))
        tau = rng.uniform(-100, 100, 3)
        fused = _forward(k.forward_dynamics(), k.mass_bias, k.params, q, qd, tau)
        generic = _forward(kernels.forward_dynamics, k.mass_bias, k.params, q, qd, tau)
        np.testing.assert_allclose(fused, generic, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fused, robot.forward_dynamics(q, qd, tau), rtol=1e-9)
