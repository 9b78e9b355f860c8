"""simulate(): run one controller on one robot in one scenario, compiled."""

from __future__ import annotations

import math

import numpy as np

from .._validation import check_positive
from ..control.base import Controller
from ..robots.base import Manipulator
from ..scenarios import Scenario
from . import _loop
from .result import SimulationDiverged, SimulationResult

__all__ = ["simulate"]

_REASONS = {
    _loop.NONFINITE: "non-finite state or torque",
    _loop.Q_BOUND: "tracking error beyond q_bound",
    _loop.TAU_BOUND: "torque beyond tau_bound",
}


def simulate(
    robot: Manipulator,
    controller: Controller,
    scenario: Scenario,
    *,
    dt: float = 1e-4,
    control_dt: float = 1e-3,
    nominal: Manipulator | None = None,
    tau_max: float | np.ndarray = np.inf,
    noise: tuple[float, float] = (0.0, 0.0),
    seed: int = 0,
    q_bound: float = 10.0,
    tau_bound: float = 1e6,
) -> SimulationResult:
    r"""Simulate the closed loop ``M q̈ + C q̇ + G = τ + τ_f + τ_d`` (eq. 5).

    The plant is integrated by fixed-step RK4 at ``dt``; the controller is a
    discrete-time system sampled every ``control_dt`` (a multiple of ``dt``)
    whose torque is held in between. The whole loop is compiled.

    Parameters
    ----------
    robot : Manipulator
        The true plant.
    controller : Controller
        Gains and law, e.g. ``control.AFoFxNTSM.paper()``.
    scenario : Scenario
        Reference, uncertainty and disturbance, initial state, horizon.
    dt : float, default 1e-4
        Plant step, s.
    control_dt : float, default 1e-3
        Control period, s; an integer multiple of ``dt``.
    nominal : Manipulator, optional
        The controller's model; default ``robot`` itself, which the
        controller then knows exactly but without τ_f and τ_d.
    tau_max : float or array, default inf
        Actuator saturation, N m (per joint if an array).
    noise : (float, float), default (0, 0)
        Standard deviation of Gaussian noise on measured q (rad) and q̇ (rad/s).
    seed : int, default 0
        Seed of the noise.
    q_bound, tau_bound : float
        Divergence thresholds on |q - q_d| (rad) and |τ| (N m).

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationDiverged
        If the state or the torque becomes non-finite or leaves the bounds;
        the message gives the time and the state.
    """
    dt = check_positive("dt", dt)
    control_dt = check_positive("control_dt", control_dt)
    if dt > control_dt:
        raise ValueError(f"dt must not exceed control_dt = {control_dt:g}, got {dt:g}")
    ratio = round(control_dt / dt)
    if not math.isclose(ratio * dt, control_dt, rel_tol=1e-9):
        raise ValueError(
            f"control_dt must be an integer multiple of dt: {control_dt:g} / {dt:g} = "
            f"{control_dt / dt:.6g}"
        )
    n = robot.n_dof
    if scenario.n_dof != n:
        raise ValueError(f"scenario has {scenario.n_dof} joints, robot has {n}")
    nominal = robot if nominal is None else nominal
    if nominal.n_dof != n:
        raise ValueError(f"nominal model has {nominal.n_dof} joints, robot has {n}")
    n_steps = round(scenario.horizon / dt)
    plant, nom = robot.kernel(), nominal.kernel()
    ck = controller.lower(n, control_dt, scenario.horizon)
    ops = tuple(np.array(a, dtype=float) for a in ck.ops)
    adapt = ck.adapt.copy()
    tmax = np.broadcast_to(np.asarray(tau_max, dtype=float), (n,)).copy()
    noise_arr = np.asarray(noise, dtype=float).reshape(2)
    N = n_steps + 1
    T = np.empty(N)
    Q, QD, QR, TAU, S = (np.empty((N, n)) for _ in range(5))
    A = np.empty((N, adapt.size))
    loop = _loop.loop_for(
        plant.forward_dynamics(), ck.law, nom.mass_bias,
        plant.mass_bias, scenario.reference, scenario.external,
    )  # fmt: skip
    status, k = loop(
        plant.params, nom.params, scenario.reference_params, scenario.external_params,
        ck.gains, ops, adapt, scenario.q0, scenario.qd0, dt, ratio, n_steps, tmax,
        float(q_bound), float(tau_bound), noise_arr, int(seed), T, Q, QD, QR, TAU, S, A,
        *_loop.workspace(n),
    )  # fmt: skip
    if status != _loop.OK:
        raise SimulationDiverged(_REASONS[status], k * dt, Q[k], QD[k], TAU[k])
    settings = {
        "controller": controller.name,
        "gains": controller.gains_dict(),
        "scenario": scenario.name,
        "robot": type(robot).__name__,
        "dt": dt,
        "control_dt": control_dt,
        "horizon": scenario.horizon,
        "tau_max": tmax.tolist(),
        "noise": noise_arr.tolist(),
        "seed": int(seed),
    }
    return SimulationResult(T, Q, QD, QR, TAU, S, A, settings)
