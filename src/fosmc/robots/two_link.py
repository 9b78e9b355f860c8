"""The textbook planar two-link arm, in closed form."""

from __future__ import annotations

import numpy as np
from numba import njit

from .._inline import allocation_free
from .base import Manipulator, perturbation_factors
from .kernels import DynamicsKernel, add_friction

__all__ = ["TwoLinkPlanar", "pack_params", "two_link_mass_bias", "unpack_params"]

# params = [θ1, θ2, θ3, k1, k2, g, B (2), T_c (2), m1, m2, l1, l2, lc1, lc2, I1, I2], with
# k1 = m1 lc1 + m2 l1 and k2 = m2 lc2. The kernel reads the first 10; the last 8 are the
# constructor's arguments, so that unpack_params rebuilds the robot.
P_THETA, P_GRAVITY, P_VISCOUS, P_COULOMB, P_ARGS, P_SIZE = 0, 5, 6, 8, 10, 18


@allocation_free
@njit(cache=True)
def two_link_mass_bias(p, q, qd, M, h):
    """Closed-form planar 2R arm (Spong et al. 2006, §7.4.1): M(q) and h(q, q̇).

    Parameters
    ----------
    p : ndarray, shape (18,)
        The parameters of :func:`pack_params` (it reads the first 10).
    q, qd : ndarray, shape (2,)
        Joint state, rad and rad/s.
    M, h : ndarray, shapes (2, 2) and (2,)
        Out: the mass matrix and C q̇ + G + friction.
    """
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M[0, 0] = p[0] + 2 * p[1] * c2
    M[0, 1] = M[1, 0] = p[2] + p[1] * c2
    M[1, 1] = p[2]
    hh = p[1] * s2
    g12 = p[4] * p[P_GRAVITY] * np.cos(q[0] + q[1])
    h[0] = -hh * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + p[3] * p[P_GRAVITY] * np.cos(q[0]) + g12
    h[1] = hh * qd[0] * qd[0] + g12
    add_friction(p[P_VISCOUS:P_COULOMB], p[P_COULOMB:P_ARGS], qd, h)


def pack_params(robot: TwoLinkPlanar) -> np.ndarray:
    """The flat parameter vector of :func:`two_link_mass_bias` (layout: ``P_*`` above).

    Parameters
    ----------
    robot : TwoLinkPlanar
        The arm.

    Returns
    -------
    ndarray, shape (18,)
        The parameter vector.
    """
    r = robot
    k1 = r.m1 * r.lc1 + r.m2 * r.l1
    p = np.array([r._t1, r._t2, r._t3, k1, r.m2 * r.lc2, r.g])
    args = [r.m1, r.m2, r.l1, r.l2, r.lc1, r.lc2, r.I1, r.I2]
    return np.concatenate([p, r.viscous, r.coulomb, np.asarray(args, dtype=float)])


def unpack_params(params: object) -> TwoLinkPlanar:
    """The :class:`TwoLinkPlanar` whose :func:`pack_params` is ``params``.

    Parameters
    ----------
    params : array_like, shape (18,)
        A vector of :func:`pack_params`.

    Returns
    -------
    TwoLinkPlanar
        The model.

    Raises
    ------
    ValueError
        If ``params`` does not have shape (18,).
    """
    p = np.asarray(params, dtype=float)
    if p.shape != (P_SIZE,):
        raise ValueError(f"params must have shape ({P_SIZE},), got {p.shape}")
    m1, m2, l1, l2, lc1, lc2, i1, i2 = (float(v) for v in p[P_ARGS:P_SIZE])
    return TwoLinkPlanar(m1, m2, l1, l2, lc1, lc2, i1, i2, float(p[P_GRAVITY]),
                         p[P_VISCOUS:P_COULOMB], p[P_COULOMB:P_ARGS])  # fmt: skip


class TwoLinkPlanar(Manipulator):
    r"""Planar 2R arm in a vertical plane, point masses or uniform rods.

    Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control", 2006, §7.4.1:
    with :math:`\theta_1 = m_1 l_{c1}^2 + m_2 (l_1^2 + l_{c2}^2) + I_1 + I_2`,
    :math:`\theta_2 = m_2 l_1 l_{c2}`, :math:`\theta_3 = m_2 l_{c2}^2 + I_2`,

    .. math:: M = \begin{bmatrix} \theta_1 + 2\theta_2 c_2 & \theta_3 + \theta_2 c_2 \\
              \theta_3 + \theta_2 c_2 & \theta_3 \end{bmatrix},\quad
              C = \theta_2 s_2 \begin{bmatrix} -\dot q_2 & -\dot q_1 - \dot q_2 \\
              \dot q_1 & 0 \end{bmatrix},

    :math:`G = g [(m_1 l_{c1} + m_2 l_1) c_1 + m_2 l_{c2} c_{12},\; m_2 l_{c2} c_{12}]`.
    Angles are measured from the horizontal.

    Parameters
    ----------
    m1, m2 : float
        Link masses (kg).
    l1, l2 : float
        Link lengths (m).
    lc1, lc2 : float, optional
        Distances from each joint to its link's centre of mass; default half the length.
    I1, I2 : float, optional
        Inertias about the centres of mass (kg m²); default those of uniform rods.
    g : float, default 9.81
        Gravity (m/s²).
    viscous, coulomb : array_like, optional
        Joint friction, see :class:`Manipulator`.
    """

    n_dof = 2

    def __init__(
        self,
        m1: float = 1.0,
        m2: float = 1.0,
        l1: float = 1.0,
        l2: float = 1.0,
        lc1: float | None = None,
        lc2: float | None = None,
        I1: float | None = None,
        I2: float | None = None,
        g: float = 9.81,
        viscous: object = None,
        coulomb: object = None,
    ) -> None:
        for name, v in (("m1", m1), ("m2", m2), ("l1", l1), ("l2", l2)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must lie in (0, inf), got {v!r}")
        self.m1, self.m2, self.l1, self.l2, self.g = m1, m2, l1, l2, g
        self.lc1 = l1 / 2 if lc1 is None else lc1
        self.lc2 = l2 / 2 if lc2 is None else lc2
        self.I1 = m1 * l1**2 / 12 if I1 is None else I1
        self.I2 = m2 * l2**2 / 12 if I2 is None else I2
        for name, v in (("I1", self.I1), ("I2", self.I2), ("lc1", self.lc1), ("lc2", self.lc2)):
            if isinstance(v, (bool, np.bool_)) or not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must lie in [0, inf) (an inertia or a length), got "
                                 f"{v!r}")  # fmt: skip
        super().__init__(viscous, coulomb)
        self._t1 = m1 * self.lc1**2 + m2 * (l1**2 + self.lc2**2) + self.I1 + self.I2
        self._t2 = m2 * l1 * self.lc2
        self._t3 = m2 * self.lc2**2 + self.I2

    def kernel(self) -> DynamicsKernel:
        """Compiled closed form: :func:`two_link_mass_bias` on :func:`pack_params`.

        Returns
        -------
        DynamicsKernel
            The closed-form kernel and its parameters.
        """
        return DynamicsKernel(two_link_mass_bias, pack_params(self), 2)

    @classmethod
    def from_params(cls, params: object) -> TwoLinkPlanar:
        """The robot of a kernel's parameter vector (see :func:`unpack_params`).

        Returns
        -------
        TwoLinkPlanar
            The model.
        """
        return unpack_params(params)

    def perturbed(self, rng: np.random.Generator, scale: float) -> TwoLinkPlanar:
        """A copy with each link's mass and inertia, and each joint's friction, scaled.

        Drawn from ``rng`` in this order, each block by one ``rng.uniform`` call
        on [1 - scale, 1 + scale]: 2 link factors (link i's m_i and I_i scaled
        together, its lengths and centre of mass kept), then 2 joint factors
        (joint i's viscous and Coulomb friction). A body whose mass and inertia
        are scaled by one positive factor stays a rigid body, so M stays
        positive definite.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the factors; it is advanced by 4 draws.
        scale : float
            The relative spread, in [0, 1).

        Returns
        -------
        TwoLinkPlanar

        Raises
        ------
        TypeError
            If ``rng`` is not a ``numpy.random.Generator`` or ``scale`` not a real number.
        ValueError
            If ``scale`` is not in [0, 1).
        """
        k, j = perturbation_factors(rng, scale, (2, 2))
        return TwoLinkPlanar(self.m1 * k[0], self.m2 * k[1], self.l1, self.l2, self.lc1,
                             self.lc2, self.I1 * k[0], self.I2 * k[1], self.g,
                             self.viscous * j, self.coulomb * j)  # fmt: skip

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        c2 = np.cos(q[1])
        m12 = self._t3 + self._t2 * c2
        return np.array([[self._t1 + 2 * self._t2 * c2, m12], [m12, self._t3]])

    def _coriolis_exact(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        h = self._t2 * np.sin(q[1])
        return h * np.array([[-qd[1], -qd[0] - qd[1]], [qd[0], 0.0]])

    def _gravity(self, q: np.ndarray) -> np.ndarray:
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        g2 = self.m2 * self.lc2 * c12
        return self.g * np.array([(self.m1 * self.lc1 + self.m2 * self.l1) * c1 + g2, g2])

    def _bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._coriolis_exact(q, qd) @ qd + self._gravity(q)

    def _coriolis_one(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._coriolis_exact(q, qd)

    def potential_energy_one(self, q: np.ndarray) -> float:
        """m_1 g y_c1 + m_2 g y_c2, heights of the centres of mass.

        Returns
        -------
        float
            P(q), J.
        """
        y1 = self.lc1 * np.sin(q[0])
        y2 = self.l1 * np.sin(q[0]) + self.lc2 * np.sin(q[0] + q[1])
        return float(self.g * (self.m1 * y1 + self.m2 * y2))
