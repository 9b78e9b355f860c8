"""A generic serial arm with standard Denavit–Hartenberg frames, on compiled RNEA."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _rnea, _tree
from .base import RecursiveModel, perturbation_factors
from .kernels import DynamicsKernel

__all__ = ["DHLink", "DHRobot", "dh_transform"]


def dh_transform(d: float, a: float, alpha: float, theta: float) -> np.ndarray:
    """The standard-DH homogeneous transform Rz(theta) Tz(d) Tx(a) Rx(alpha), (4, 4).

    Parameters
    ----------
    d, a, alpha : float
        DH offset (m), length (m) and twist (rad), as for :class:`DHLink`.
    theta : float
        Joint angle θ, rad.

    Returns
    -------
    ndarray, shape (4, 4)
        The homogeneous transform.
    """
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True)
class DHLink:
    """One revolute link in standard DH convention.

    Parameters
    ----------
    d, a, alpha : float
        DH offset (m), length (m) and twist (rad).
    offset : float
        Joint-angle offset (rad): θ = q + offset.
    mass : float
        Link mass (kg).
    com : sequence of 3 floats
        Centre of mass in the link frame (m).
    inertia : sequence of 6 floats or (3, 3)
        Inertia about the centre of mass in the link frame, as
        [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] (kg m²) or a full matrix.
    motor_inertia, gear_ratio : float
        Jm (kg m²) and G; the joint sees the armature G² Jm.
    """

    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    offset: float = 0.0
    mass: float = 0.0
    com: Sequence[float] = (0.0, 0.0, 0.0)
    inertia: Sequence[float] | np.ndarray = field(default=(0.0,) * 6)
    motor_inertia: float = 0.0
    gear_ratio: float = 1.0

    def inertia_matrix(self) -> np.ndarray:
        """The 3x3 inertia tensor about the centre of mass.

        Returns
        -------
        ndarray, shape (3, 3)
            The symmetric inertia tensor, kg m².
        """
        i = np.asarray(self.inertia, dtype=float)
        if i.shape == (3, 3):
            return i
        xx, yy, zz, xy, yz, xz = i
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


class DHRobot(RecursiveModel):
    """Serial revolute arm from standard DH links, evaluated by compiled RNEA.

    M(q) comes from RNEA with unit accelerations, C q̇ + G from RNEA with
    zero acceleration (Luh, Walker & Paul 1980; Walker & Orin 1982), so all
    dynamic terms come from one routine.

    Parameters
    ----------
    links : sequence of DHLink
        The links, base to tip.
    gravity : sequence of 3 floats, default (0, 0, -9.81)
        Gravity in the base frame (m/s²).
    name : str
        A label.
    viscous, coulomb : array_like, optional
        Joint friction, see :class:`Manipulator`.
    """

    def __init__(
        self,
        links: Sequence[DHLink],
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        name: str = "DHRobot",
        viscous: object = None,
        coulomb: object = None,
    ) -> None:
        if len(links) < 1:
            raise ValueError("links must hold at least one DHLink")
        self.links = tuple(links)
        self.n_dof = len(self.links)
        self.name = name
        self.gravity_vector = np.asarray(gravity, dtype=float).reshape(3)
        super().__init__(viscous, coulomb)
        L = self.links
        self.dh = np.array([[lk.d, lk.a, lk.alpha, lk.offset] for lk in L])
        self.masses = np.array([lk.mass for lk in L])
        self.coms = np.array([np.asarray(lk.com, float) for lk in L])
        self.inertias = np.array([lk.inertia_matrix() for lk in L])
        self.armature = np.array([lk.gear_ratio**2 * lk.motor_inertia for lk in L])
        if np.any(self.masses < 0):
            raise ValueError(f"link masses must be >= 0, got {self.masses}")
        for k, (lk, inertia) in enumerate(zip(L, self.inertias, strict=True)):
            if not np.all(np.isfinite(inertia)) or not np.allclose(inertia, inertia.T):
                raise ValueError(f"link {k}'s inertia must be a finite symmetric tensor, got "
                                 f"{lk.inertia!r}")  # fmt: skip
            low = float(np.linalg.eigvalsh(inertia).min())
            if low < -1e-12 * max(1.0, float(np.abs(inertia).max())):
                raise ValueError(f"link {k}'s inertia must be positive semi-definite (the mass "
                                 f"matrix would be indefinite): its least principal moment is "
                                 f"{low:.3g} kg m², from {lk.inertia!r}")  # fmt: skip
            if not (np.isfinite(lk.motor_inertia) and lk.motor_inertia >= 0):
                raise ValueError(f"link {k}'s motor_inertia must be >= 0, got "
                                 f"{lk.motor_inertia!r}")  # fmt: skip

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """(dh, mass, com, inertia, armature): the flat arrays of the compiled kernels."""
        return self.dh, self.masses, self.coms, self.inertias, self.armature

    def kernel(self) -> DynamicsKernel:
        """Compiled dynamics: the arm as a joint tree (:func:`fosmc.robots._tree.tree_mass_bias`).

        The tree kernel (RNEA for h, CRBA for M) is a little faster than the DH
        recursion, which needs n + 1 RNEA passes for M; the Python methods keep
        the DH recursion, so that the two implementations check each other. The
        parameters are those of the tree (:func:`fosmc.robots._tree.flatten_tree`):
        ``URDFRobot.from_params`` rebuilds the same dynamics from them.

        Returns
        -------
        DynamicsKernel
            The tree kernel and its flat parameters.
        """
        p = _tree.flatten_tree(self.tree_arrays(), self.gravity_vector, self.viscous,
                               self.coulomb)  # fmt: skip
        return DynamicsKernel(_tree.tree_mass_bias, p, self.n_dof)

    def perturbed(self, rng: np.random.Generator, scale: float) -> DHRobot:
        """A copy with each link's mass and inertia, and each joint's rotor and friction, scaled.

        Drawn from ``rng`` in this order, each block by one ``rng.uniform`` call
        on [1 - scale, 1 + scale]: n link factors (link i's mass and inertia
        tensor scaled together, its geometry and centre of mass kept), then n
        joint factors (joint i's motor inertia Jm, so its armature G² Jm, and
        its viscous and Coulomb friction). A body whose mass and inertia are
        scaled by one positive factor stays a rigid body, so M stays positive
        definite.

        Parameters
        ----------
        rng : numpy.random.Generator
            The source of the factors; it is advanced by 2 n draws.
        scale : float
            The relative spread, in [0, 1).

        Returns
        -------
        DHRobot
            With the same name and gravity.

        Raises
        ------
        TypeError
            If ``rng`` is not a ``numpy.random.Generator`` or ``scale`` not a real number.
        ValueError
            If ``scale`` is not in [0, 1).
        """
        k, j = perturbation_factors(rng, scale, (self.n_dof, self.n_dof))
        links = [dataclasses.replace(lk, mass=lk.mass * ki, inertia=lk.inertia_matrix() * ki,
                                     motor_inertia=lk.motor_inertia * ji)
                 for lk, ki, ji in zip(self.links, k, j, strict=True)]  # fmt: skip
        return DHRobot(links, self.gravity_vector, self.name, self.viscous * j,
                       self.coulomb * j)  # fmt: skip

    def tree_arrays(self) -> dict:
        """The arm as a joint tree (see :mod:`fosmc.robots._tree`).

        Joint i sits at standard-DH frame i-1: its placement is the fixed part
        Tz(d) Tx(a) Rx(alpha) of DH transform i-1 followed by Rz(offset_i), and
        link i's inertia is carried into joint i's frame through the fixed part of
        DH transform i (the mapping of ``pinocchio_bridge`` and of the PUMA URDF).

        Returns
        -------
        dict
            The joint-tree arrays, by name (``parent``, ``R0``, ``p0``, ``axis``, ``mass``,
            …).
        """
        n = self.n_dof
        R0, p0 = np.empty((n, 3, 3)), np.empty((n, 3))
        com, inertia = np.empty((n, 3)), np.empty((n, 3, 3))
        prev = np.eye(4)
        for i, lk in enumerate(self.links):
            co, so = np.cos(lk.offset), np.sin(lk.offset)
            R0[i] = prev[:3, :3] @ np.array([[co, -so, 0.0], [so, co, 0.0], [0.0, 0.0, 1.0]])
            p0[i] = prev[:3, 3]
            X = dh_transform(lk.d, lk.a, lk.alpha, 0.0)
            R = X[:3, :3]
            com[i] = R @ np.asarray(lk.com, float) + X[:3, 3]
            inertia[i] = R @ lk.inertia_matrix() @ R.T
            prev = X
        return {"parent": np.arange(n) - 1.0, "R0": R0, "p0": p0,
                "axis": np.tile([0.0, 0.0, 1.0], (n, 1)), "mass": self.masses, "com": com,
                "inertia": inertia, "armature": self.armature}  # fmt: skip

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        out = np.empty((self.n_dof, self.n_dof))
        ws = np.empty(_rnea.workspace_size(self.n_dof))
        _rnea.mass_matrix(*self.arrays, np.ascontiguousarray(q), out, ws)
        return out

    def _rnea(self, q, qd, qdd, g) -> np.ndarray:
        tau = np.empty(self.n_dof)
        ws = np.empty(_rnea.workspace_size(self.n_dof))
        q, qd = np.ascontiguousarray(q), np.ascontiguousarray(qd)
        _rnea.rnea(*self.arrays, q, qd, qdd, g, tau, ws)
        return tau

    def link_transforms(self, q: np.ndarray) -> list[np.ndarray]:
        """Base-to-link-frame homogeneous transforms T_0i, i = 1..n, at q (n,).

        Returns
        -------
        list of ndarray
            n homogeneous transforms, each (4, 4).
        """
        T = np.eye(4)
        out = []
        for lk, qi in zip(self.links, q):
            T = T @ dh_transform(lk.d, lk.a, lk.alpha, qi + lk.offset)
            out.append(T)
        return out

    def potential_energy_one(self, q: np.ndarray) -> float:
        """Σ -m_i gᵀ p_ci, with p_ci the centre of mass of link i in the base frame.

        Returns
        -------
        float
            P(q), J.
        """
        pe = 0.0
        for T, m, c in zip(self.link_transforms(q), self.masses, self.coms):
            p = T[:3, :3] @ c + T[:3, 3]
            pe -= m * float(self.gravity_vector @ p)
        return pe

    def locked(self, keep: int, at: Sequence[float] | None = None) -> DHRobot:
        """A copy with joints ``keep+1..n`` locked at ``at`` (default 0), their mass kept.

        The locked links become one rigid body fixed to link ``keep``: masses add,
        the centre of mass is the mass-weighted mean, and the inertia tensors are
        rotated into link ``keep``'s frame and shifted by the parallel-axis theorem.

        Returns
        -------
        DHRobot
            The arm with ``keep`` joints.
        """
        if not 1 <= keep < self.n_dof:
            raise ValueError(f"keep must lie in [1, {self.n_dof - 1}], got {keep!r}")
        at = np.zeros(self.n_dof - keep) if at is None else np.asarray(at, float)
        base = self.links[keep - 1]
        bodies = [(base.mass, np.asarray(base.com, float), base.inertia_matrix(), np.eye(3))]
        T = np.eye(4)
        for lk, qi in zip(self.links[keep:], at):
            T = T @ dh_transform(lk.d, lk.a, lk.alpha, qi + lk.offset)
            R = T[:3, :3]
            bodies.append(
                (lk.mass, R @ np.asarray(lk.com, float) + T[:3, 3], lk.inertia_matrix(), R)
            )
        m = sum(b[0] for b in bodies)
        c = sum(b[0] * b[1] for b in bodies) / m if m > 0 else np.zeros(3)
        inertia = np.zeros((3, 3))
        for mi, pi, Ii, Ri in bodies:
            r = pi - c
            inertia += Ri @ Ii @ Ri.T + mi * (r @ r * np.eye(3) - np.outer(r, r))
        merged = DHLink(
            base.d, base.a, base.alpha, base.offset, m, tuple(c), inertia,
            base.motor_inertia, base.gear_ratio,
        )  # fmt: skip
        links = (*self.links[: keep - 1], merged)
        return DHRobot(
            links, self.gravity_vector, f"{self.name} ({keep}-DOF, locked)",
            self.viscous[:keep], self.coulomb[:keep],
        )  # fmt: skip
