"""Compiled dynamics of a kinematic tree of revolute joints (URDF robots).

The tree is lowered to flat arrays, joints ordered so that a parent comes
before its children (Pinocchio's order):

``parent`` (n,), the parent's index (float64 or int), -1 for the root; ``R0``
(n, 3, 3) and ``p0`` (n, 3), the fixed placement of joint i in its parent's
joint frame; ``axis`` (n, 3), the unit rotation axis in joint i's frame;
``mass`` (n,); ``com`` (n, 3) and ``inertia`` (n, 3, 3), the centre of mass and
the inertia about it, in joint i's frame (after the joint's motion);
``armature`` (n,).

Joint i's frame is R_i = R0_i Rot(a_i, q_i) and p_i = p0_i in its parent's
frame. h = C q̇ + G comes from the recursive Newton–Euler algorithm in these
frames (Luh, Walker & Paul 1980; Featherstone, "Rigid Body Dynamics
Algorithms", 2008, §5.3) and M from the composite-rigid-body algorithm
(Featherstone 2008, §6.2), written with 3-vectors: the composite inertia of a
subtree about its joint's origin, and the force and moment that a unit
acceleration of that joint needs, carried up to each ancestor.

:func:`tree_mass_bias` is the compiled kernel of such a tree (of a
:class:`~fosmc.robots.URDFRobot`, and of a :class:`~fosmc.robots.DHRobot`
lowered to one), on the flat vector that :func:`flatten_tree` packs and
:func:`unpack_tree` reads back.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from .kernels import add_friction

# The tree arrays in the order of the parameter vector, and the shape of one joint's entry.
TREE_FIELDS: dict[str, tuple[int, ...]] = {
    "parent": (), "R0": (3, 3), "p0": (3,), "axis": (3,), "mass": (), "com": (3,),
    "inertia": (3, 3), "armature": (),
}  # fmt: skip


@njit(cache=True, inline="always")
def _rot(R0, a, q, R):
    """R = R0 · Rot(a, q) (Rodrigues)."""
    c, s = np.cos(q), np.sin(q)
    t = 1.0 - c
    x, y, z = a[0], a[1], a[2]
    r00, r01, r02 = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    r10, r11, r12 = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    r20, r21, r22 = t * x * z - s * y, t * y * z + s * x, c + t * z * z
    for i in range(3):
        b0, b1, b2 = R0[i, 0], R0[i, 1], R0[i, 2]
        R[i, 0] = b0 * r00 + b1 * r10 + b2 * r20
        R[i, 1] = b0 * r01 + b1 * r11 + b2 * r21
        R[i, 2] = b0 * r02 + b1 * r12 + b2 * r22


@njit(cache=True)
def kinematics(R0, axis, q, R):
    """Every joint's rotation R_i (n, 3, 3) at q."""
    for i in range(q.shape[0]):
        _rot(R0[i], axis[i], q[i], R[i])


@njit(cache=True, inline="always")
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def rnea(parent, R, p0, axis, mass, com, inertia, armature, qd, qdd, gravity, tau, ws):
    """τ = M q̈ + C q̇ + G for rotations ``R`` from :func:`kinematics`; ``ws`` is (5 n, 3)."""
    n = qd.shape[0]
    w = ws[0:n]
    wd = ws[n : 2 * n]
    vd = ws[2 * n : 3 * n]
    fa = ws[3 * n : 4 * n]
    na = ws[4 * n : 5 * n]
    fa[:] = 0.0
    na[:] = 0.0
    for i in range(n):
        Ri = R[i]
        lam = int(parent[i])
        if lam < 0:
            wl = (0.0, 0.0, 0.0)
            wdl = (0.0, 0.0, 0.0)
            vl = (-gravity[0], -gravity[1], -gravity[2])
        else:
            wl = (w[lam, 0], w[lam, 1], w[lam, 2])
            wdl = (wd[lam, 0], wd[lam, 1], wd[lam, 2])
            p = p0[i]
            c1 = _cross(wl, p)
            c2 = _cross(wl, c1)
            c3 = _cross(wdl, p)
            vl = (vd[lam, 0] + c3[0] + c2[0], vd[lam, 1] + c3[1] + c2[1],
                  vd[lam, 2] + c3[2] + c2[2])  # fmt: skip
        a = axis[i]
        # into frame i: x_i = R_iᵀ x_parent
        rw = (Ri[0, 0] * wl[0] + Ri[1, 0] * wl[1] + Ri[2, 0] * wl[2],
              Ri[0, 1] * wl[0] + Ri[1, 1] * wl[1] + Ri[2, 1] * wl[2],
              Ri[0, 2] * wl[0] + Ri[1, 2] * wl[1] + Ri[2, 2] * wl[2])  # fmt: skip
        rwd = (Ri[0, 0] * wdl[0] + Ri[1, 0] * wdl[1] + Ri[2, 0] * wdl[2],
               Ri[0, 1] * wdl[0] + Ri[1, 1] * wdl[1] + Ri[2, 1] * wdl[2],
               Ri[0, 2] * wdl[0] + Ri[1, 2] * wdl[1] + Ri[2, 2] * wdl[2])  # fmt: skip
        for k in range(3):
            vd[i, k] = Ri[0, k] * vl[0] + Ri[1, k] * vl[1] + Ri[2, k] * vl[2]
        aq = (a[0] * qd[i], a[1] * qd[i], a[2] * qd[i])
        cc = _cross(rw, aq)
        for k in range(3):
            w[i, k] = rw[k] + aq[k]
            wd[i, k] = rwd[k] + cc[k] + a[k] * qdd[i]
        wi = (w[i, 0], w[i, 1], w[i, 2])
        wdi = (wd[i, 0], wd[i, 1], wd[i, 2])
        c = com[i]
        t1 = _cross(wdi, c)
        t2 = _cross(wi, c)
        t3 = _cross(wi, t2)
        m = mass[i]
        F = (m * (vd[i, 0] + t1[0] + t3[0]), m * (vd[i, 1] + t1[1] + t3[1]),
             m * (vd[i, 2] + t1[2] + t3[2]))  # fmt: skip
        J = inertia[i]
        jw = (J[0, 0] * wi[0] + J[0, 1] * wi[1] + J[0, 2] * wi[2],
              J[1, 0] * wi[0] + J[1, 1] * wi[1] + J[1, 2] * wi[2],
              J[2, 0] * wi[0] + J[2, 1] * wi[1] + J[2, 2] * wi[2])  # fmt: skip
        wjw = _cross(wi, jw)
        cF = _cross(c, F)
        for k in range(3):
            fa[i, k] += F[k]
            na[i, k] += (J[k, 0] * wdi[0] + J[k, 1] * wdi[1] + J[k, 2] * wdi[2] + wjw[k]
                         + cF[k])  # fmt: skip
    for i in range(n - 1, -1, -1):
        a = axis[i]
        tau[i] = a[0] * na[i, 0] + a[1] * na[i, 1] + a[2] * na[i, 2] + armature[i] * qdd[i]
        lam = int(parent[i])
        if lam >= 0:
            Ri = R[i]
            f = (Ri[0, 0] * fa[i, 0] + Ri[0, 1] * fa[i, 1] + Ri[0, 2] * fa[i, 2],
                 Ri[1, 0] * fa[i, 0] + Ri[1, 1] * fa[i, 1] + Ri[1, 2] * fa[i, 2],
                 Ri[2, 0] * fa[i, 0] + Ri[2, 1] * fa[i, 1] + Ri[2, 2] * fa[i, 2])  # fmt: skip
            pf = _cross(p0[i], f)
            for k in range(3):
                fa[lam, k] += f[k]
                na[lam, k] += (Ri[k, 0] * na[i, 0] + Ri[k, 1] * na[i, 1] + Ri[k, 2] * na[i, 2]
                               + pf[k])  # fmt: skip


@njit(cache=True)
def crba(parent, R, p0, axis, mass, com, inertia, armature, M, ws):
    """M(q) (n, n) by the composite-rigid-body algorithm; ``ws`` is (n, 13) scratch."""
    n = parent.shape[0]
    # composite of each subtree about its joint origin, in its frame: m, h = m c, J (3x3)
    for i in range(n):
        m = mass[i]
        c = com[i]
        ws[i, 0] = m
        for k in range(3):
            ws[i, 1 + k] = m * c[k]
        cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
        for r in range(3):
            for s in range(3):
                ws[i, 4 + 3 * r + s] = inertia[i][r, s] + m * ((cc if r == s else 0.0)
                                                            - c[r] * c[s])  # fmt: skip
    for i in range(n - 1, -1, -1):
        lam = int(parent[i])
        if lam < 0:
            continue
        Ri = R[i]
        p = p0[i]
        m = ws[i, 0]
        h = (Ri[0, 0] * ws[i, 1] + Ri[0, 1] * ws[i, 2] + Ri[0, 2] * ws[i, 3],
             Ri[1, 0] * ws[i, 1] + Ri[1, 1] * ws[i, 2] + Ri[1, 2] * ws[i, 3],
             Ri[2, 0] * ws[i, 1] + Ri[2, 1] * ws[i, 2] + Ri[2, 2] * ws[i, 3])  # fmt: skip
        ws[lam, 0] += m
        for k in range(3):
            ws[lam, 1 + k] += h[k] + m * p[k]
        pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
        ph = p[0] * h[0] + p[1] * h[1] + p[2] * h[2]
        for r in range(3):
            for s in range(3):
                rjr = 0.0  # (R J Rᵀ)_rs
                for u in range(3):
                    for v in range(3):
                        rjr += Ri[r, u] * ws[i, 4 + 3 * u + v] * Ri[s, v]
                e = 1.0 if r == s else 0.0
                ws[lam, 4 + 3 * r + s] += (rjr + m * (pp * e - p[r] * p[s])
                                           + 2.0 * ph * e - p[r] * h[s] - h[r] * p[s])  # fmt: skip
    for j in range(n):
        a = axis[j]
        m = ws[j, 0]
        hj = (ws[j, 1], ws[j, 2], ws[j, 3])
        f = _cross(a, hj)  # force of the subtree under a unit acceleration of joint j
        nm = (ws[j, 4] * a[0] + ws[j, 5] * a[1] + ws[j, 6] * a[2],
              ws[j, 7] * a[0] + ws[j, 8] * a[1] + ws[j, 9] * a[2],
              ws[j, 10] * a[0] + ws[j, 11] * a[1] + ws[j, 12] * a[2])  # fmt: skip
        M[j, j] = a[0] * nm[0] + a[1] * nm[1] + a[2] * nm[2] + armature[j]
        i = j
        while int(parent[i]) >= 0:
            Ri = R[i]
            p = p0[i]
            fr = (Ri[0, 0] * f[0] + Ri[0, 1] * f[1] + Ri[0, 2] * f[2],
                  Ri[1, 0] * f[0] + Ri[1, 1] * f[1] + Ri[1, 2] * f[2],
                  Ri[2, 0] * f[0] + Ri[2, 1] * f[1] + Ri[2, 2] * f[2])  # fmt: skip
            pf = _cross(p, fr)
            nm = (Ri[0, 0] * nm[0] + Ri[0, 1] * nm[1] + Ri[0, 2] * nm[2] + pf[0],
                  Ri[1, 0] * nm[0] + Ri[1, 1] * nm[1] + Ri[1, 2] * nm[2] + pf[1],
                  Ri[2, 0] * nm[0] + Ri[2, 1] * nm[1] + Ri[2, 2] * nm[2] + pf[2])  # fmt: skip
            f = fr
            i = int(parent[i])
            ai = axis[i]
            M[i, j] = ai[0] * nm[0] + ai[1] * nm[1] + ai[2] * nm[2]
            M[j, i] = M[i, j]


# --- the compiled kernel and its parameter vector --------------------------------------------
# params = [n, gravity (3), then each field of TREE_FIELDS for every joint (n x its size),
#           viscous B (n), Coulomb T_c (n)]; tree_mass_bias walks the same offsets.
def flatten_tree(arrays: Mapping[str, object], gravity: object, viscous: object,
                 coulomb: object) -> np.ndarray:  # fmt: skip
    """The flat parameter vector of :func:`tree_mass_bias` from the tree arrays."""
    a = arrays
    n = len(a["mass"])
    return np.concatenate([
        [n], gravity, np.asarray(a["parent"], float), np.ravel(a["R0"]), np.ravel(a["p0"]),
        np.ravel(a["axis"]), a["mass"], np.ravel(a["com"]), np.ravel(a["inertia"]),
        a["armature"], viscous, coulomb,
    ])  # fmt: skip


def unpack_tree(params: object) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray,
                                         np.ndarray]:  # fmt: skip
    """``(arrays, gravity, viscous, coulomb)`` of a vector from :func:`flatten_tree`."""
    p = np.asarray(params, dtype=float)
    if p.ndim != 1 or p.size < 1 or p[0] != int(p[0]) or p[0] < 1:
        raise ValueError("params must be a vector that starts with the number of joints")
    n = int(p[0])
    per_joint = sum(int(np.prod(shape)) for shape in TREE_FIELDS.values()) + 2
    if p.size != 4 + n * per_joint:
        raise ValueError(f"params of {n} joints must hold {4 + n * per_joint} values, "
                         f"got {p.size}")  # fmt: skip
    arrays, o = {}, 4
    for key, shape in TREE_FIELDS.items():
        size = n * int(np.prod(shape))
        arrays[key] = p[o : o + size].reshape((n, *shape)).copy()
        o += size
    return arrays, p[1:4].copy(), p[o : o + n].copy(), p[o + n : o + 2 * n].copy()


@njit(cache=True, _nrt=True)  # allocates its scratch; _nrt set so the loop cannot unset it
def tree_mass_bias(p, q, qd, M, h):
    """Joint tree: M by CRBA and h by RNEA, the rotations computed once."""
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
    kinematics(R0, axis, q, R)
    crba(parent, R, p0, axis, mass, com, inertia, arm, M, wc)
    rnea(parent, R, p0, axis, mass, com, inertia, arm, qd, zero, p[1:4], h, wr)
    add_friction(p[o : o + n], p[o + n : o + 2 * n], qd, h)
