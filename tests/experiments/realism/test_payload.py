"""Puma560.with_payload: a point mass at the wrist, against physics and the model identities."""

import numpy as np
import pytest

from fosmc.robots import Puma560, puma560_corke
from fosmc.robots.puma560 import PAYLOAD_G, WRIST_LENGTHS

ROBOT = Puma560()
MASS = 2.5
LOADED = ROBOT.with_payload(MASS)
Q = np.random.default_rng(7).uniform(-np.pi, np.pi, (40, 3))
CORKE = puma560_corke(3)
RZ_PI = np.diag([-1.0, -1.0, 1.0])  # AKB's base x, y point opposite to Corke's
OFFSET = np.array([0.0, np.pi, np.pi])  # Corke's angles are AKB's + π at joints 2, 3


def wrist_corke(q):
    """The wrist centre from Corke's DH model (angles shifted by π at joints 2, 3), AKB's base."""
    T = CORKE.link_transforms(np.asarray(q) + OFFSET)[-1]
    p = T[:3, 3] + T[:3, :3] @ [0.0, 0.0, WRIST_LENGTHS["d4"]] - [0.0, 0.0, 26.45 * 0.0254]
    return RZ_PI @ p


def jacobian(q, h=1e-6):
    J = np.empty((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        J[:, k] = (wrist_corke(q + e) - wrist_corke(q - e)) / (2 * h)
    return J


@pytest.mark.parametrize("q", Q[:10])
def test_inertia_gains_m_jt_j_of_the_independent_kinematics(q):
    """ΔM = m Jᵀ J with J from Corke's DH kinematics, not from the AKB mapping."""
    J = jacobian(q)
    np.testing.assert_allclose(LOADED.mass_matrix(q) - ROBOT.mass_matrix(q), MASS * J.T @ J,
                               atol=2e-3)  # fmt: skip


@pytest.mark.parametrize("q", Q[:10])
def test_gravity_gains_the_gradient_of_m_g_z(q):
    J = jacobian(q)
    dG = -J.T @ np.array([0.0, 0.0, -MASS * PAYLOAD_G])
    np.testing.assert_allclose(LOADED.gravity(q) - ROBOT.gravity(q), dG, atol=1e-3)


def test_gravity_torque_is_m_g_times_the_lever_arm():
    """At q = 0 the forearm is vertical: joint 3's lever is a3, joint 2's a2 - a3; with the
    forearm horizontal (q3 = ±π/2) joint 3's lever is d4."""
    a2, a3, d4 = WRIST_LENGTHS["a2"], WRIST_LENGTHS["a3"], WRIST_LENGTHS["d4"]
    mg = MASS * PAYLOAD_G
    dG = np.abs(LOADED.gravity(np.zeros(3)) - ROBOT.gravity(np.zeros(3)))
    np.testing.assert_allclose(dG, [0.0, mg * (a2 - a3), mg * a3], atol=1e-12)
    for q3 in (np.pi / 2, -np.pi / 2):
        q = np.array([0.3, 0.0, q3])
        d3 = abs((LOADED.gravity(q) - ROBOT.gravity(q))[2])
        assert d3 == pytest.approx(mg * d4, rel=1e-12)


def test_the_loaded_arm_keeps_the_model_identities():
    """M symmetric positive definite, Ṁ - 2C skew, G = ∇P."""
    h = 1e-6
    for q in Q[:15]:
        M = LOADED.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        qd = np.cos(q)
        Mdot = (LOADED.mass_matrix(q + h * qd) - LOADED.mass_matrix(q - h * qd)) / (2 * h)
        S = Mdot - 2 * LOADED.coriolis_matrix(q, qd)
        np.testing.assert_allclose(S, -S.T, atol=1e-6)
        grad = [(LOADED.potential_energy(q + h * e) - LOADED.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(3)]  # fmt: skip
        np.testing.assert_allclose(LOADED.gravity(q), grad, atol=1e-6)


def test_zero_mass_and_bad_input():
    np.testing.assert_array_equal(ROBOT.with_payload(0.0).constants, ROBOT.constants)
    assert not np.array_equal(LOADED.constants, ROBOT.constants)
    np.testing.assert_array_equal(LOADED.motor_inertia, ROBOT.motor_inertia)
    for bad in (-1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="mass"):
            ROBOT.with_payload(bad)
    with pytest.raises(ValueError, match="offset"):
        ROBOT.with_payload(1.0, offset=np.nan)


def test_offset_moves_the_mass_along_the_forearm():
    """A mass further out along the forearm loads joint 3 more, by m g × the extra lever."""
    q = np.array([0.0, 0.0, np.pi / 2])
    g0 = LOADED.gravity(q)[2] - ROBOT.gravity(q)[2]
    g1 = ROBOT.with_payload(MASS, offset=0.1).gravity(q)[2] - ROBOT.gravity(q)[2]
    assert abs(g1) - abs(g0) == pytest.approx(MASS * PAYLOAD_G * 0.1, rel=1e-12)
