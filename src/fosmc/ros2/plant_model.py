"""The simulated arm behind ``fosmc ros2 plant``: fosmc's plant, or MuJoCo, and a drive.

:class:`PlantModel` holds the arm's state and advances it by one control
period under a held torque (zero-order hold), as :func:`fosmc.simulate` does:
RK4 substeps of ``dt`` on the robot's compiled forward dynamics, with the
scenario's τ_f + τ_d evaluated at every RK4 stage (engine ``"fosmc"``), or
``mj_step`` with MuJoCo's RK4 (engine ``"mujoco"``, as :func:`fosmc.simulate`'s
mujoco engine steps: τ_f + τ_d − T_c sign(q̇) added at every stage by MuJoCo's
passive callback, which is global to the process, so a plant installs its own
only around its own steps and puts the previous one back; a robot without links,
such as the AKB PUMA 560, is refused). The drive's model is the
simulator's: the torque is saturated at ``tau_max``, and the state it reports
is what a :class:`fosmc.sim.Sensor` measures (encoder rounding, the seeded
noise of :func:`fosmc.simulate`, velocity measured or by filtered difference).
Nothing here knows about ROS.
"""

from __future__ import annotations

import math
import threading

import numpy as np
from numba import njit

from ..sim import Sensor
from ..sim.normal import NO_SPARE, measurement_noise

__all__ = ["ENGINES", "PlantModel"]

ENGINES = ("fosmc", "mujoco")
_STEPPERS: dict = {}  # (forward, mass_bias, external) -> the compiled control period
_MJ_LOCK = threading.Lock()  # one MuJoCo plant steps at a time (mjcb_passive is global)


def _stepper(fwd, mb, ext):
    """``advance(pp, ep, base, dt, ratio, q, qd, tau, ...)``: ``ratio`` RK4 steps, compiled.

    Step j integrates [t, t + dt) with t = (base + j) dt, the simulator's times.
    The kernels are free variables, bound when it is compiled (once per process).
    """
    key = (fwd, mb, ext)
    if key in _STEPPERS:
        return _STEPPERS[key]

    def advance(pp, ep, base, dt, ratio, q, qd, tau, M, h, L, tx, qt, qdt, KQ, KV):
        n = q.shape[0]
        for j in range(ratio):
            t = (base + j) * dt
            for i in range(n):
                qt[i] = q[i]
                qdt[i] = qd[i]
            for st in range(4):
                c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)  # RK4 nodes 0, ½, ½, 1
                ext(t + c * dt, qt, qdt, ep, tx)
                for i in range(n):
                    tx[i] += tau[i]
                fwd(mb, pp, qt, qdt, tx, M, h, L, KV[st])
                for i in range(n):
                    KQ[st, i] = qdt[i]
                if st < 3:
                    cn = 1.0 if st == 2 else 0.5
                    for i in range(n):
                        qt[i] = q[i] + cn * dt * KQ[st, i]
                        qdt[i] = qd[i] + cn * dt * KV[st, i]
            for i in range(n):
                q[i] += dt / 6.0 * (KQ[0, i] + 2.0 * KQ[1, i] + 2.0 * KQ[2, i] + KQ[3, i])
                qd[i] += dt / 6.0 * (KV[0, i] + 2.0 * KV[1, i] + 2.0 * KV[2, i] + KV[3, i])

    _STEPPERS[key] = njit(advance)
    return _STEPPERS[key]


@njit
def _seed(seed):
    np.random.seed(seed)  # noqa: NPY002 - numba's generator, the one fosmc.simulate draws from


class PlantModel:
    """A simulated arm and its drive, one control period at a time (see the module docstring).

    Parameters
    ----------
    robot : Manipulator
        The true plant.
    scenario : Scenario
        Its initial state and its τ_f + τ_d (the reference is the controller's business).
    dt : float
        The integration step, s; ``control_dt`` is an integer multiple of it.
    control_dt : float
        The control period, s: :meth:`advance` holds a torque over one.
    tau_max : float or array (n,)
        The drive's saturation, N m, > 0 (``inf`` for none).
    sensor : Sensor, optional
        What the drive reports; default the exact state.
    noise : (float, float)
        Standard deviations of the noise on q and q̇, as in :func:`fosmc.simulate`.
    seed : int
        The noise's seed, as in :func:`fosmc.simulate`.
    engine : {"fosmc", "mujoco"}
        Who integrates: fosmc's RK4 on the robot's kernel, or MuJoCo (fosmc[mujoco]).
    """

    def __init__(self, robot, scenario, dt: float, control_dt: float, tau_max=math.inf,
                 sensor: Sensor | None = None, noise=(0.0, 0.0), seed: int = 0,
                 engine: str = "fosmc") -> None:  # fmt: skip
        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
        n = robot.n_dof
        if scenario.n_dof != n:
            raise ValueError(f"scenario has {scenario.n_dof} joints, robot has {n}")
        if not (dt > 0 and control_dt > 0 and dt <= control_dt):
            raise ValueError(f"need 0 < dt <= control_dt, got dt = {dt!r}, control_dt = "
                             f"{control_dt!r}")  # fmt: skip
        self.ratio = round(control_dt / dt)
        if not math.isclose(self.ratio * dt, control_dt, rel_tol=1e-9):
            raise ValueError(f"control_dt must be an integer multiple of dt: {control_dt:g} / "
                             f"{dt:g}")  # fmt: skip
        self.robot, self.scenario, self.engine = robot, scenario, engine
        self.dt, self.control_dt, self.n_dof = float(dt), float(control_dt), n
        self.tau_max = np.broadcast_to(np.asarray(tau_max, dtype=float), (n,)).copy()
        if not np.all(self.tau_max > 0):
            raise ValueError(f"tau_max must lie in (0, inf], got {tau_max!r}")
        self.sensor = Sensor() if sensor is None else sensor
        self.noise = np.asarray(noise, dtype=float).reshape(2)
        if not (np.all(np.isfinite(self.noise)) and np.all(self.noise >= 0)):
            raise ValueError(f"noise must be 2 finite standard deviations >= 0, got {noise!r}")
        self.seed = int(seed)
        self._res = self.sensor.resolutions(n)
        self._alpha = self.sensor.filter_coefficient(self.control_dt)
        self.joint_names = None  # MuJoCo's, for engine "mujoco"; else the robot's
        if engine == "fosmc":
            k = robot.kernel()
            self._pp = np.ascontiguousarray(k.params, dtype=float)
            self._advance = _stepper(k.forward_dynamics(), k.mass_bias, scenario.external)
            self._ws = (np.zeros((n, n)), np.zeros(n), np.zeros((n, n)), np.zeros(n),
                        np.zeros(n), np.zeros(n), np.zeros((4, n)), np.zeros((4, n)))  # fmt: skip
        else:
            self._mujoco_setup()
        self.reset()
        if engine == "fosmc":  # compile now, not at the first period
            q, qd = self.q.copy(), self.qd.copy()
            self._advance(self._pp, scenario.external_params, 0, self.dt, 1, q, qd,
                          np.zeros(n), *self._ws)  # fmt: skip

    def _mujoco_setup(self) -> None:
        from .. import mujoco as mj  # MissingExtraError without fosmc[mujoco]
        from ..robots import DHRobot, URDFRobot
        from ..scenarios import no_external

        if not isinstance(self.robot, (URDFRobot, DHRobot)):
            what = type(self.robot).__name__
            why = (" is the AKB PUMA 560's closed form of lumped inertial constants, with no "
                   "links: use engine 'fosmc', or robot puma560-urdf" if what == "Puma560"
                   else " has no links: use engine 'fosmc'")  # fmt: skip
            raise ValueError(f"engine 'mujoco' needs a robot with links (puma560-urdf, ur5, "
                             f"panda or a .urdf file); {what}{why}")  # fmt: skip
        plant = mj.load(self.robot, dt=self.dt)
        order = mj.joint_order(self.robot, plant.model)
        if not np.array_equal(order, np.arange(self.n_dof)):
            raise ValueError("MuJoCo orders this robot's joints differently from fosmc; the "
                             "mujoco engine takes robots whose orders agree")  # fmt: skip
        self._mj, self._m = mj.mujoco, plant.model
        mj.configure(self._m, self.dt)
        self.joint_names = list(getattr(plant.robot, "joint_names", []) or []) or None
        sc, coulomb = self.scenario, np.asarray(plant.robot.coulomb, dtype=float)
        self._callback = None  # installed only around this plant's mj_step (see advance)
        if sc.external is not no_external or np.any(coulomb != 0):
            buf = np.zeros(self.n_dof)

            def passive(m, d) -> None:  # τ_f + τ_d - T_c sign(q̇) at every RK4 stage
                sc.external(d.time, d.qpos, d.qvel, sc.external_params, buf)
                d.qfrc_passive[:] += buf - coulomb * np.sign(d.qvel)

            self._callback = passive

    def reset(self) -> None:
        """Back to the scenario's initial state at t = 0 (the sensor and its noise too)."""
        self.q = np.array(self.scenario.q0, dtype=float)
        self.qd = np.array(self.scenario.qd0, dtype=float)
        self.ticks = 0
        self._first = True
        self._qm_prev = np.zeros(self.n_dof)
        self._vf = np.zeros(self.n_dof)
        _seed(self.seed)
        self._spare = NO_SPARE  # the normal draws' spare (fosmc.sim.normal), cleared by a seed
        if self.engine == "mujoco":
            self._d = self._mj.MjData(self._m)
            self._d.qpos[:], self._d.qvel[:] = self.q, self.qd

    @property
    def time(self) -> float:
        """The plant's time, s: ticks × control_dt."""
        return self.ticks * self.ratio * self.dt

    @property
    def time_ns(self) -> int:
        """:attr:`time` in integer nanoseconds (a message's stamp)."""
        return round(self.time * 1e9)

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The state the drive reports now; call once per control period, as the simulator does.

        Returns
        -------
        q, qd : ndarray (n,)
            Measured positions (rad) and velocities (rad/s).
        """
        n, res, noise = self.n_dof, self._res, self.noise
        qm, qdm = np.empty(n), np.empty(n)
        period = self.control_dt
        for i in range(n):  # the order of fosmc.simulate's draws: q then q̇, joint by joint
            nq, nv, *spare = measurement_noise(noise, *self._spare)
            self._spare = tuple(spare)
            qi = self.q[i]
            if res[i] > 0.0:
                qi = res[i] * np.floor(qi / res[i] + 0.5)
            qm[i] = qi + nq
            if self.sensor.velocity == "difference":
                if self._first:
                    self._qm_prev[i] = qm[i]
                raw = (qm[i] - self._qm_prev[i]) / period
                self._vf[i] = self._alpha * self._vf[i] + (1.0 - self._alpha) * raw
                self._qm_prev[i] = qm[i]
                qdm[i] = self._vf[i]
            else:
                qdm[i] = self.qd[i] + nv
        self._first = False
        return qm, qdm

    def advance(self, tau) -> np.ndarray:
        """Hold ``tau`` (saturated) over one control period; the state moves on by one.

        Parameters
        ----------
        tau : array_like (n,)
            The commanded torque, N m.

        Returns
        -------
        ndarray (n,)
            The torque applied (after the saturation).
        """
        applied = np.clip(np.asarray(tau, dtype=float), -self.tau_max, self.tau_max)
        base = self.ticks * self.ratio
        if self.engine == "fosmc":
            self._advance(self._pp, self.scenario.external_params, base, self.dt, self.ratio,
                          self.q, self.qd, applied, *self._ws)  # fmt: skip
        else:
            d, mj = self._d, self._mj
            with _MJ_LOCK:  # MuJoCo's callback is the process's: this plant's, for its steps
                previous = mj.get_mjcb_passive()
                mj.set_mjcb_passive(self._callback)
                try:
                    for j in range(self.ratio):
                        d.time = (base + j) * self.dt
                        d.qfrc_applied[:] = applied
                        mj.mj_step(self._m, d)
                finally:
                    mj.set_mjcb_passive(previous)
            self.q[:], self.qd[:] = d.qpos, d.qvel
        self.ticks += 1
        if not (np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.qd))):
            raise RuntimeError(f"the plant diverged at t = {self.time:g} s: q = {self.q}, "
                               f"qd = {self.qd}, tau = {applied}")  # fmt: skip
        return applied
