"""The 3-DOF PUMA 560 of Armstrong, Khatib & Burdick (1986), wrist locked.

B. Armstrong, O. Khatib and J. Burdick, "The explicit dynamic model and
inertial parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510–518.
The paper's ref. [48] model: joints 1–3 move, the wrist is locked at
q4 = q5 = q6 = 0 (so C4 = C5 = 1, S4 = S5 = 0 in AKB's expressions) and its
mass is kept, and the motor (rotor) inertias Im1..Im3 are included.

The inertia terms a11..a33 and the gravity terms are AKB's closed form
(their Tables A1 and A3, with the wrist terms at q4 = q5 = 0). The velocity
terms are not copied from a table: ``_puma560_akb_coriolis.py`` is generated
from this M by Christoffel symbols (``tools/generate_puma560_akb.py``), so
that they cannot disagree with it. Some tables of these terms in circulation
are inconsistent with their own M; one widely copied MATLAB listing also has
``+ 2 +`` for ``+ 2 (`` in a11, ``cos(q2)`` for ``cos(q3)`` in a22 and
``cos(q1)`` for ``cos(q2)`` in G2.

AKB's joint angles follow their modified-DH frames; they are not the angles of
the Corke/Paul standard-DH model (:func:`puma560_corke`). The gravity terms
have AKB's sign: τ = M q̈ + C q̇ + G.
"""

from __future__ import annotations

import numpy as np

from ._puma560_akb import (
    P_COULOMB,
    P_GRAVITY,
    P_INERTIA,
    P_MOTOR,
    P_SIZE,
    P_VISCOUS,
    _definite_on_grid,
    akb_forward_dynamics,
    akb_mass_bias,
    gravity_trig,
    mass_bias_kernel,
)
from ._puma560_akb_coriolis import coriolis_matrix as _coriolis_kernel
from .base import Manipulator, perturbation_factors
from .kernels import DynamicsKernel
from .puma560_corke import puma560_corke

__all__ = [
    "AKB_GRAVITY",
    "AKB_INERTIA",
    "AKB_MOTOR_INERTIA",
    "PAYLOAD_G",
    "WRIST_LENGTHS",
    "Puma560",
    "akb_forward_dynamics",
    "akb_mass_bias",
    "pack_params",
    "unpack_params",
]

# Armstrong, Khatib & Burdick 1986, Table A2 ("inertial constants", kg m^2).
AKB_INERTIA = np.array(
    [1.43, 1.75, 1.38, 0.69, 0.372, 0.333, 0.298, -0.134, 0.0238, -0.0213, -0.0142,
     -0.011, -0.00379, 0.00164, 0.00125, 0.00124, 0.000642, 0.000431, 0.0003,
     -0.000202, -0.0001, -0.000058, 0.00004]
)  # fmt: skip
# Motor (rotor) inertias of joints 1-3 reflected to the joint, kg m^2 (AKB Table A2).
AKB_MOTOR_INERTIA = np.array([1.14, 4.71, 0.827])
# Gravitational constants g1..g5, N m (AKB Table A4).
AKB_GRAVITY = np.array([-37.2, -8.44, 1.02, 0.249, -0.0282])
# a2, a3, d3, d4 (m) placing the wrist centre: Corke & Armstrong-Hélouvry's consensus (1994,
# as in puma560_corke). In AKB's frames it is at (-a3, -d4, 0) in frame 3 (α3 = +90°), the
# signs that AKB's own I5, I8, I12 and g2 carry.
WRIST_LENGTHS = {"a2": 0.4318, "a3": 0.0203, "d3": 0.15005, "d4": 0.4318}
PAYLOAD_G = 9.81  # m/s², the gravity of ``with_payload``


def pack_params(robot: Puma560) -> np.ndarray:
    """The flat parameter vector of :func:`akb_mass_bias` (layout: the ``P_*`` offsets).

    Parameters
    ----------
    robot : Puma560
        The model.

    Returns
    -------
    ndarray, shape (37,)
        The parameter vector.
    """
    return np.concatenate([robot.constants, robot.gravity_terms, robot.viscous, robot.coulomb])


def unpack_params(params: object) -> Puma560:
    """The :class:`Puma560` whose :func:`pack_params` is ``params`` (37 floats).

    Parameters
    ----------
    params : array_like (37,)
        A parameter vector.

    Returns
    -------
    Puma560
        The model.
    """
    p = np.asarray(params, dtype=float)
    if p.shape != (P_SIZE,):
        raise ValueError(f"params must have shape ({P_SIZE},), got {p.shape}")
    return Puma560(p[P_INERTIA:P_MOTOR], p[P_MOTOR:P_GRAVITY], p[P_GRAVITY:P_VISCOUS],
                   p[P_VISCOUS:P_COULOMB], p[P_COULOMB:P_SIZE])  # fmt: skip


class Puma560(Manipulator):
    """The 3-DOF PUMA 560 of Armstrong, Khatib & Burdick (1986), the paper's plant.

    Parameters
    ----------
    inertia : array_like, shape (23,), optional
        AKB inertial constants I1..I23 (kg m²); default :data:`AKB_INERTIA`.
    motor_inertia : array_like, shape (3,), optional
        Im1..Im3 (kg m²); default :data:`AKB_MOTOR_INERTIA`.
    gravity_terms : array_like, shape (5,), optional
        g1..g5 (N m); default :data:`AKB_GRAVITY`. Scale them by 0 for no gravity.
    viscous, coulomb : array_like, optional
        Joint friction, see :class:`Manipulator`; off by default.

    Examples
    --------
    >>> robot = Puma560()
    >>> robot.mass_matrix([0.0, 0.0, 0.0]).shape
    (3, 3)
    """

    n_dof = 3

    def __init__(
        self,
        inertia: object = None,
        motor_inertia: object = None,
        gravity_terms: object = None,
        viscous: object = None,
        coulomb: object = None,
    ) -> None:
        self.inertia_constants = _vector("inertia", inertia, AKB_INERTIA)
        self.motor_inertia = _vector("motor_inertia", motor_inertia, AKB_MOTOR_INERTIA)
        self.gravity_terms = _vector("gravity_terms", gravity_terms, AKB_GRAVITY)
        super().__init__(viscous, coulomb)
        self.constants = np.concatenate([self.inertia_constants, self.motor_inertia])
        self._check_positive_definite()

    def _check_positive_definite(self) -> None:
        """Refuse constants whose M(q) is not positive definite (a plant no physics allows).

        AKB's constants have signs of their own (I8 < 0), so each is not checked
        alone; M(q) depends on q2 and q3 only, and is checked on a 16 x 16 grid of
        them (its entries are trigonometric polynomials of degree 2).
        """
        if np.any(self.motor_inertia < 0):
            raise ValueError(f"motor_inertia must be >= 0 (kg m²), got {self.motor_inertia}")
        g = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        q2, q3 = np.meshgrid(g, g, indexing="ij")
        q = np.stack([np.zeros_like(q2), q2, q3], -1).reshape(-1, 3)
        low = np.linalg.eigvalsh(self.mass_matrix(q)).min(axis=1)
        if not np.all(low > 0):  # NaN fails too
            k = int(np.argmin(low))
            raise ValueError(f"the inertia constants give a mass matrix that is not positive "
                             f"definite: at q = {np.round(q[k], 3)} its least eigenvalue is "
                             f"{low[k]:.3g} kg m² (check their signs and magnitudes against "
                             "AKB Table A1)")  # fmt: skip

    @staticmethod
    def corke(n_dof: int = 3):
        """The PUMA 560 of Corke & Armstrong-Hélouvry (1994) as a DHRobot; see puma560_corke.

        Returns
        -------
        DHRobot
            The Corke model (:func:`puma560_corke`).
        """
        return puma560_corke(n_dof)

    def kernel(self) -> DynamicsKernel:
        """Compiled closed-form dynamics: :func:`akb_mass_bias` on :func:`pack_params`.

        Returns
        -------
        DynamicsKernel
            The closed-form kernel, its parameters and its fused forward dynamics.
        """
        return DynamicsKernel(akb_mass_bias, pack_params(self), 3, akb_forward_dynamics)

    @classmethod
    def from_params(cls, params: object) -> Puma560:
        """The robot of a kernel's parameter vector (see :func:`unpack_params`).

        Returns
        -------
        Puma560
            The model.
        """
        return unpack_params(params)

    def perturbed(self, rng: np.random.Generator, scale: float) -> Puma560:
        """A copy with its constants scaled by independent factors from U(1 - scale, 1 + scale).

        Drawn from ``rng`` in this order, each block by one ``rng.uniform`` call:
        23 factors for I1..I23, 3 for Im1..Im3, 5 for g1..g5 (31 draws in all,
        also for ``scale = 0``). Joint i's friction (viscous and Coulomb) is
        scaled by the factor of its rotor inertia Im_i. These are the draws and
        the products of ``fosmc sweep`` (``robot.perturbation``) since its
        first release, so that a Monte Carlo gives the same plants.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the factors; it is advanced by 31 draws.
        scale : float
            The relative spread, in [0, 1).

        Returns
        -------
        Puma560

        Raises
        ------
        TypeError
            If ``rng`` is not a ``numpy.random.Generator`` or ``scale`` not a real number.
        ValueError
            If ``scale`` is not in [0, 1), or if the perturbed M(q) is not
            positive definite at every point of a 96 × 96 grid of (q2, q3) (M
            does not depend on q1). Independent factors can break it only for a
            large spread: none in 300 draws at each scale up to 0.8, 1 in 150 at 0.9.
        """
        fi, fm, fg = perturbation_factors(rng, scale, (23, 3, 5))
        robot = Puma560(self.inertia_constants * fi, self.motor_inertia * fm,
                        self.gravity_terms * fg, self.viscous * fm, self.coulomb * fm)  # fmt: skip
        if not _definite_on_grid(robot.constants, 96):
            raise ValueError(f"the perturbed inertia matrix is not positive definite everywhere "
                             f"(scale {scale!r}); draw again, or use a smaller scale")  # fmt: skip
        return robot

    def with_payload(self, mass: float, offset: float = 0.0) -> Puma560:
        """A copy carrying a point mass at the wrist centre (or ``offset`` beyond it).

        The mass enters AKB's lumped constants so that M gains m Jᵀ J and G
        gains ∂(m g z)/∂q exactly, J the Jacobian of the point p(q), with
        r = a2 c2 + A3 c23 - D4 s23 and p = (c1 r - d3 s1, s1 r + d3 c1,
        -a2 s2 - A3 s23 - D4 c23) in AKB's base frame (z up), A3 = -a3 and
        D4 = -(d4 + offset) (:data:`WRIST_LENGTHS`). The changes are

        - I1 += m (A3² + d3²), I2 += m a2², I3 += m a2², I4 += m a2 d3,
          I5 += -m a2 D4, I6 += m (A3² + D4²), I7 += m (D4² - A3²),
          I8 += m d3 D4, I10 += -2 m A3 D4, I12 += m a2 A3, I13 += m d3 A3;
        - g1 += -m g a2, g2 += m g D4, g4 += -m g A3 (g = :data:`PAYLOAD_G`).

        A point has no inertia of its own about its centre; the rotor inertias
        and friction are unchanged.

        Parameters
        ----------
        mass : float
            The payload, kg, finite and >= 0.
        offset : float, default 0
            Its distance beyond the wrist centre along the forearm axis, m, finite.

        Returns
        -------
        Puma560
        """
        m, off = float(mass), float(offset)
        if not (np.isfinite(m) and m >= 0.0):
            raise ValueError(f"mass must be a finite number of kg >= 0, got {mass!r}")
        if not np.isfinite(off):
            raise ValueError(f"offset must be a finite distance in m, got {offset!r}")
        L = WRIST_LENGTHS
        a2, A3, d3, D4 = L["a2"], -L["a3"], L["d3"], -(L["d4"] + off)
        di = np.zeros(23)
        for k, v in {1: A3**2 + d3**2, 2: a2**2, 3: a2**2, 4: a2 * d3, 5: -a2 * D4,
                     6: A3**2 + D4**2, 7: D4**2 - A3**2, 8: d3 * D4, 10: -2.0 * A3 * D4,
                     12: a2 * A3, 13: d3 * A3}.items():  # fmt: skip
            di[k - 1] = m * v
        dg = m * PAYLOAD_G * np.array([-a2, D4, 0.0, -A3, 0.0])
        inertia, gravity = self.inertia_constants + di, self.gravity_terms + dg
        return Puma560(inertia, self.motor_inertia.copy(), gravity, self.viscous.copy(),
                       self.coulomb.copy())  # fmt: skip

    def _mass_bias(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        M, h = np.empty((3, 3)), np.empty(3)
        mass_bias_kernel(np.ascontiguousarray(q), np.ascontiguousarray(qd), self.constants,
                         self.gravity_terms, 0, M, h)  # fmt: skip
        return M, h

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return self._mass_bias(q, np.zeros(3))[0]

    def _bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._mass_bias(q, qd)[1]

    def _gravity(self, q: np.ndarray) -> np.ndarray:
        out = np.empty(3)
        s2, c2, s23, c23 = np.sin(q[1]), np.cos(q[1]), np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
        gravity_trig(s2, c2, s23, c23, self.gravity_terms, 0, out)
        return out

    def _coriolis_one(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        out = np.empty((3, 3))
        _coriolis_kernel(np.ascontiguousarray(q), np.ascontiguousarray(qd), self.constants, out)
        return out

    def potential_energy_one(self, q: np.ndarray) -> float:
        """P(q) with ∂P/∂q = G: g1 s2 - g3 c2 + (g4 s23 - (g2 + g5) c23).

        Returns
        -------
        float
            P(q), J.
        """
        g = self.gravity_terms
        s2, c2 = np.sin(q[1]), np.cos(q[1])
        s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
        return float(g[0] * s2 - g[2] * c2 + g[3] * s23 - (g[1] + g[4]) * c23)


def _vector(name: str, value: object, default: np.ndarray) -> np.ndarray:
    if value is None:
        return default.copy()
    v = np.asarray(value, dtype=float)
    if v.shape != default.shape or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite array of shape {default.shape}, got {value!r}")
    return v
