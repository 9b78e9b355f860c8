"""Lowering of robot models to compiled kernels on flat float64 arrays.

Every model provides :meth:`Manipulator.kernel`, a :class:`DynamicsKernel`:
a compiled function ``mass_bias(params, q, qd, M, h)`` that writes M(q) into
``M`` (n, n) and h = C(q, q̇) q̇ + G(q) + friction(q̇) into ``h`` (n,), and
the flat parameter array ``params`` it reads. The simulator and the
controllers take the pair and call it with no Python in the loop; the
compiled forward dynamics :func:`forward_dynamics` is built on it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._inline import allocation_free
from . import _tree
from ._linalg import spd_solve
from .puma560 import forward_kernel, mass_bias_kernel


class DynamicsKernel(NamedTuple):
    """A compiled ``mass_bias(params, q, qd, M, h)`` and its ``params``, for ``n_dof`` joints.

    ``forward``, if given, is a compiled forward dynamics with the signature of
    :func:`forward_dynamics`, ``forward(mass_bias, params, q, qd, tau, M, h, L, qdd)``,
    specialised to this model (it may ignore ``mass_bias`` and the scratch);
    :meth:`forward_dynamics` returns it, or the generic one.
    """

    mass_bias: object
    params: np.ndarray
    n_dof: int
    forward: object = None

    def forward_dynamics(self):
        """The compiled forward dynamics of this model (see the class docstring)."""
        return forward_dynamics if self.forward is None else self.forward


@njit(cache=True)
def _friction(v, c, qd, h):
    for i in range(qd.shape[0]):
        s = 1.0 if qd[i] > 0 else (-1.0 if qd[i] < 0 else 0.0)
        h[i] += v[i] * qd[i] + c[i] * s


# --- PUMA 560, AKB closed form: params = [I1..I23, Im1..Im3, g1..g5, B(3), Tc(3)]
@allocation_free
@njit(cache=True, fastmath={"reassoc", "contract", "nsz"})
def akb_mass_bias(p, q, qd, M, h):
    """AKB PUMA 560: M and h from the closed form and the generated Coriolis terms."""
    mass_bias_kernel(q, qd, p, p, 26, M, h)
    for i in range(3):  # friction B q̇ + T_c sign(q̇)
        v = qd[i]
        h[i] += p[31 + i] * v + p[34 + i] * (1.0 if v > 0 else (-1.0 if v < 0 else 0.0))


@njit(cache=True, inline="always")
def _akb_friction(p, i, v):
    """B_i v + T_c,i sign(v), joint ``i`` of the AKB parameter vector."""
    return p[31 + i] * v + p[34 + i] * (1.0 if v > 0 else (-1.0 if v < 0 else 0.0))


@allocation_free
@njit(cache=False, fastmath={"reassoc", "contract", "nsz"})  # takes a function: see _loop
def akb_forward_dynamics(mass_bias, p, q, qd, tau, M, h, L, qdd):
    """AKB PUMA 560: q̈ = M⁻¹ (τ - h) with M and h kept in registers.

    The signature of :func:`forward_dynamics`; ``mass_bias`` and the scratch
    ``M, h, L`` are not used.
    """
    f0 = tau[0] - _akb_friction(p, 0, qd[0])
    f1 = tau[1] - _akb_friction(p, 1, qd[1])
    f2 = tau[2] - _akb_friction(p, 2, qd[2])
    qdd[0], qdd[1], qdd[2] = forward_kernel(q, qd, f0, f1, f2, p, p, 26)


# --- URDF trees: params = [n, g(3), parent(n), R0(9n), p0(3n), axis(3n), mass(n), com(3n),
#                           inertia(9n), armature(n), B(n), Tc(n)]
@njit(cache=True, _nrt=True)  # allocates its scratch; _nrt set so the loop cannot unset it
def tree_mass_bias(p, q, qd, M, h):
    """URDF tree: M by CRBA and h by RNEA, the rotations computed once."""
    n = q.shape[0]
    o = 4
    parent = p[o : o + n]
    o += n
    R0 = p[o : o + 9 * n].reshape((n, 3, 3))
    o += 9 * n
    p0 = p[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    axis = p[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    mass = p[o : o + n]
    o += n
    com = p[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    inertia = p[o : o + 9 * n].reshape((n, 3, 3))
    o += 9 * n
    arm = p[o : o + n]
    o += n
    ws = np.empty(9 * n + 13 * n + 15 * n + n)  # one allocation for all the scratch
    R = ws[: 9 * n].reshape((n, 3, 3))
    wc = ws[9 * n : 22 * n].reshape((n, 13))
    wr = ws[22 * n : 37 * n].reshape((5 * n, 3))
    zero = ws[37 * n :]
    zero[:] = 0.0
    _tree.kinematics(R0, axis, q, R)
    _tree.crba(parent, R, p0, axis, mass, com, inertia, arm, M, wc)
    _tree.rnea(parent, R, p0, axis, mass, com, inertia, arm, qd, zero, p[1:4], h, wr)
    _friction(p[o : o + n], p[o + n : o + 2 * n], qd, h)


def tree_params(robot) -> np.ndarray:
    """Flatten a URDFRobot for :func:`tree_mass_bias`."""
    arrays = {"parent": robot.parent, "R0": robot.R0, "p0": robot.p0, "axis": robot.axis,
              "mass": robot.masses, "com": robot.coms, "inertia": robot.inertias,
              "armature": robot.armature}  # fmt: skip
    return flatten_tree(arrays, robot.gravity_vector, robot.viscous, robot.coulomb)


def flatten_tree(arrays, gravity, viscous, coulomb) -> np.ndarray:
    """The flat parameter vector of :func:`tree_mass_bias` from the tree arrays."""
    a = arrays
    n = len(a["mass"])
    return np.concatenate([
        [n], gravity, np.asarray(a["parent"], float), np.ravel(a["R0"]), np.ravel(a["p0"]),
        np.ravel(a["axis"]), a["mass"], np.ravel(a["com"]), np.ravel(a["inertia"]),
        a["armature"], viscous, coulomb,
    ])  # fmt: skip


# --- planar two-link: params = [t1, t2, t3, k1, k2, g, B(2), Tc(2)]
@allocation_free
@njit(cache=True)
def two_link_mass_bias(p, q, qd, M, h):
    """Closed-form planar 2R arm (Spong et al. 2006, §7.4.1)."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M[0, 0] = p[0] + 2 * p[1] * c2
    M[0, 1] = M[1, 0] = p[2] + p[1] * c2
    M[1, 1] = p[2]
    hh = p[1] * s2
    g12 = p[4] * p[5] * np.cos(q[0] + q[1])
    h[0] = -hh * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + p[3] * p[5] * np.cos(q[0]) + g12
    h[1] = hh * qd[0] * qd[0] + g12
    _friction(p[6:8], p[8:10], qd, h)


@allocation_free
@njit(cache=False)  # takes a compiled function: not cacheable, see fosmc.sim._loop
def forward_dynamics(mass_bias, params, q, qd, tau, M, h, L, qdd):
    """q̈ = M⁻¹ (τ - h), with caller-owned scratch M, h, L (no allocation)."""
    mass_bias(params, q, qd, M, h)
    for i in range(h.shape[0]):
        h[i] = tau[i] - h[i]
    spd_solve(M, h, L, qdd)
