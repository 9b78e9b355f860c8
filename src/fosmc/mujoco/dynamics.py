"""MuJoCo's M and h beside fosmc's, at random states: the dynamics cross-check.

MuJoCo's inertia matrix is ``mj_fullM`` of its composite-rigid-body ``M``
(rotor inertias, ``dof_armature``, on the diagonal); its bias is
``qfrc_bias`` (Coriolis, centrifugal and gravity forces, by recursive
Newton–Euler) minus ``qfrc_passive`` (the joint damping, -B q̇). fosmc's are
:meth:`~fosmc.robots.Manipulator.mass_matrix` and h = C q̇ + G + B q̇
(:meth:`~fosmc.robots.Manipulator.inverse_dynamics` at q̈ = 0, without the
Coulomb term, which MuJoCo does not have: :func:`fosmc.simulate` (engine="mujoco") adds
it). The two are independent implementations (MuJoCo's C, fosmc's compiled
RNEA/CRBA or DH recursion), and for a URDF file also independent readings of
it (MuJoCo's parser against Pinocchio's).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from .._validation import check_int, check_positive, check_type
from ..robots import Manipulator
from .model import Plant, load

__all__ = ["DynamicsCheck", "compare_dynamics", "joint_order", "mass_bias"]


def mass_bias(model: mujoco.MjModel, q: object, qd: object,
              data: mujoco.MjData | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """MuJoCo's M(q) (n, n) and h(q, q̇) = ``qfrc_bias - qfrc_passive`` (n,).

    Parameters
    ----------
    model : mujoco.MjModel
        The model.
    q, qd : array_like (nv,)
        Joint positions (rad) and velocities (rad/s), finite.
    data : mujoco.MjData, optional
        Scratch to reuse; default a new one.

    Returns
    -------
    M, h : ndarray
    """
    d = mujoco.MjData(model) if data is None else data
    n = model.nv
    for name, v in (("q", q), ("qd", qd)):
        a = np.asarray(v, dtype=float)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be {n} finite values, got {v!r}")
    d.qpos[:] = q
    d.qvel[:] = qd
    mujoco.mj_forward(model, d)
    M = np.zeros((n, n))
    mujoco.mj_fullM(model, d, M)
    return M, d.qfrc_bias - d.qfrc_passive


def joint_order(robot: Manipulator, model: mujoco.MjModel) -> np.ndarray:
    """For each of MuJoCo's joints, the index of fosmc's joint of the same name.

    Parameters
    ----------
    robot : Manipulator
        The fosmc model; joints matched by ``joint_names`` when it has them
        (a DHRobot's are ``joint1`` .. ``jointn``, as :func:`~fosmc.mujoco.to_mjcf` writes).
    model : mujoco.MjModel
        The MuJoCo model.

    Returns
    -------
    ndarray of int (n,)
        The identity when the names do not match one to one and the counts agree.

    Raises
    ------
    ValueError
        If the numbers of joints differ.
    """
    n = robot.n_dof
    if model.nv != n:
        raise ValueError(f"the MuJoCo model has {model.nv} joints, the fosmc robot {n}")
    names = getattr(robot, "joint_names", None) or [f"joint{i + 1}" for i in range(n)]
    mj = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(n)]
    if sorted(names) == sorted(mj) and len(set(names)) == n:
        return np.array([names.index(x) for x in mj])
    return np.arange(n)


@dataclasses.dataclass(frozen=True)
class DynamicsCheck:
    """The largest differences between MuJoCo's M, h and fosmc's over a set of states.

    Attributes
    ----------
    states : int
        Number of random states.
    M_error, h_error : float
        max |M_MuJoCo - M_fosmc| (kg m²) and max |h_MuJoCo - h_fosmc| (N m).
    M_scale, h_scale : float
        max |M_fosmc| and max |h_fosmc| over the same states.
    """

    states: int
    M_error: float
    h_error: float
    M_scale: float
    h_scale: float

    def __str__(self) -> str:
        return (f"{self.states} states: max |ΔM| = {self.M_error:.3g} kg m² (of max |M| = "
                f"{self.M_scale:.3g}), max |Δh| = {self.h_error:.3g} N m (of max |h| = "
                f"{self.h_scale:.3g})")  # fmt: skip


def compare_dynamics(robot: Manipulator, model: object = None, *, states: int = 20,
                     seed: int = 0, qd_max: float = 2.0) -> DynamicsCheck:  # fmt: skip
    """MuJoCo's M and h against fosmc's at random states (see the module docstring).

    Parameters
    ----------
    robot : Manipulator
        fosmc's model.
    model : optional
        MuJoCo's: anything :func:`fosmc.mujoco.load` takes, or a :class:`Plant`;
        default the MJCF written from ``robot`` (regularised where MuJoCo needs
        it, so that the difference is the regularisation's effect).
    states : int, default 20
        Number of states, >= 1: q uniform on [-π, π], q̇ on [-qd_max, qd_max].
    seed : int, default 0
        Seed of ``numpy.random.default_rng``.
    qd_max : float, default 2.0
        rad/s, > 0.

    Returns
    -------
    DynamicsCheck
    """
    check_type("robot", robot, Manipulator, "a fosmc.robots.Manipulator")
    states = check_int("states", states, 1)
    qd_max = check_positive("qd_max", qd_max)
    plant = model if isinstance(model, Plant) else load(robot if model is None else model)
    m = plant.model
    order = joint_order(robot, m)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(check_int("seed", seed, 0))
    n = robot.n_dof
    errs, scales = np.zeros(2), np.zeros(2)
    for _ in range(states):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-qd_max, qd_max, n)
        Mj, hj = mass_bias(m, q[order], qd[order], d)
        Mf = robot.mass_matrix(q)[np.ix_(order, order)]
        hf = (robot.inverse_dynamics(q, qd, np.zeros(n)) - robot.coulomb * np.sign(qd))[order]
        errs = np.maximum(errs, [np.max(np.abs(Mj - Mf)), np.max(np.abs(hj - hf))])
        scales = np.maximum(scales, [np.max(np.abs(Mf)), np.max(np.abs(hf))])
    return DynamicsCheck(states, float(errs[0]), float(errs[1]), float(scales[0]),
                         float(scales[1]))  # fmt: skip
