"""A real drive in the loop: quantizing encoder, differenced velocity, delay, applied torque.

Each condition is checked on its own against what it must do, with small
laws of our own that expose what the controller measured (through ``s``,
which the loop records) or that ignore the state (so that a delay is a pure
shift), and the TDE of ATDENTSM is recomputed from the recorded run.
"""

import dataclasses

import numpy as np
import pytest
from numba import njit

import fosmc
from fosmc import Drive, control, robots, scenarios
from fosmc.control._common import sig, switch
from fosmc.law import ControllerKernel
from fosmc.sim import Sensor

SC = scenarios.paper_case(2, 0.2)
ROBOT = robots.Puma560()


@njit
def _show_q_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """Computed-torque PD that records the measured q in s."""
    for i in range(q.shape[0]):
        s[i] = q[i]
    tau[:] = M @ (qddr - g.kd * (qd - qdr) - g.kp * (q - qr)) + h


@njit
def _show_qd_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """The same law, recording the measured q̇ in s."""
    for i in range(q.shape[0]):
        s[i] = qd[i]
    tau[:] = M @ (qddr - g.kd * (qd - qdr) - g.kp * (q - qr)) + h


@njit
def _open_loop_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """A torque that depends on time only (through q_d): a delay must shift it exactly."""
    for i in range(q.shape[0]):
        tau[i] = 5.0 * qr[i] + 2.0 * qdr[i]
        s[i] = 0.0


def _with_law(law):
    @dataclasses.dataclass(frozen=True)
    class Shown(control.ComputedTorquePD):
        def lower(self, n_dof, control_dt, horizon):
            k = super().lower(n_dof, control_dt, horizon)
            return ControllerKernel(law, k.gains, k.ops, k.adapt)

    return Shown()


def _ticks(r, control_dt):
    ratio = round(control_dt / r.settings["dt"])
    return slice(0, len(r.time) - 1, ratio)  # the last sample is not a tick


def test_an_encoder_gives_only_multiples_of_its_resolution():
    res = np.array([1e-3, 2.5e-4, 4e-3])
    r = fosmc.simulate(ROBOT, _with_law(_show_q_law), SC, control_dt=1e-3,
                       drive=Drive(sensor=Sensor(resolution=tuple(res))))  # fmt: skip
    qm = r.s[_ticks(r, 1e-3)]
    counts = qm / res
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    assert np.all(np.abs(qm - r.q[_ticks(r, 1e-3)]) <= res / 2 + 1e-15)  # nearest multiple
    assert len(np.unique(qm[:, 1])) > 10  # it moved through many counts
    exact = fosmc.simulate(ROBOT, _with_law(_show_q_law), SC, control_dt=1e-3)
    free = exact.s[_ticks(exact, 1e-3)] / res
    assert not np.allclose(free, np.round(free))


def test_differenced_velocity_is_the_filtered_difference_of_the_measured_position():
    cdt, fc = 1e-3, 50.0
    sensor = Sensor(resolution=1e-4, velocity="difference", cutoff=fc)
    vel = fosmc.simulate(
        ROBOT, _with_law(_show_qd_law), SC, control_dt=cdt, drive=Drive(sensor=sensor)
    )
    # the measured position of this run: the true q at each tick, to the nearest count
    # (one run, not a second one with a law that records q: two loops compiled apart may
    # round the plant differently, and a count could flip)
    qm = 1e-4 * np.floor(vel.q[_ticks(vel, cdt)] / 1e-4 + 0.5)
    v = vel.s[_ticks(vel, cdt)]
    a = np.exp(-2 * np.pi * fc * cdt)
    expect = np.zeros_like(qm)
    for k in range(1, len(qm)):
        expect[k] = a * expect[k - 1] + (1 - a) * (qm[k] - qm[k - 1]) / cdt
    np.testing.assert_allclose(v, expect, rtol=1e-12, atol=1e-12)
    assert np.all(v[0] == 0.0)  # a drive starts from rest
    raw = fosmc.simulate(ROBOT, _with_law(_show_qd_law), SC, control_dt=cdt,
                         drive=Drive(sensor=Sensor(velocity="difference")))  # fmt: skip
    assert not np.allclose(raw.s, vel.s)  # the filter does something


def test_a_delay_shifts_the_torque_by_exactly_one_control_period():
    cdt = 1e-3
    ctrl = _with_law(_open_loop_law)
    now = fosmc.simulate(ROBOT, ctrl, SC, control_dt=cdt)
    late = fosmc.simulate(ROBOT, ctrl, SC, control_dt=cdt, drive=Drive(delay=1))
    ratio = round(cdt / now.settings["dt"])
    # (the last sample, at the horizon, is no tick: each run holds its last torque there)
    np.testing.assert_array_equal(late.tau[ratio:-1], now.tau[: -ratio - 1])
    assert np.all(late.tau[:ratio] == 0.0)
    assert late.settings["delay"] == 1 and now.settings["delay"] == 0
    assert not np.array_equal(late.tau, now.tau)


def _atdentsm_commands(r, ctrl, cdt, applied: bool):
    """ATDENTSM's command at each tick, recomputed from the run (ratio 1, exact sensing)."""
    L = cdt
    mbar = np.asarray(ctrl.mbar)
    qr, qdr, qddr = SC.reference_at(r.time)
    sig_, sw = sig.py_func, switch.py_func
    cmd = np.zeros_like(r.tau)
    for k in range(len(r.time) - 1):
        prev = (r.tau[k - 1] if applied else cmd[k - 1]) if k else np.zeros(3)
        adapt = r.adaptive[k - 1] if k else np.full(3, ctrl.k0)
        for i in range(3):
            ed = r.qd[k, i] - qdr[k, i]
            s = (r.q[k, i] - qr[k, i]) + sig_(ed, ctrl.rho) / ctrl.beta
            started = k >= 1
            H = prev[i] - mbar[i] * (r.qd[k, i] - r.qd[k - 1, i]) / L if started else 0.0
            u = (qddr[k, i] - (ctrl.beta / ctrl.rho) * sig_(ed, 2 - ctrl.rho)
                 - adapt[i] * sw(s, ctrl.phi))  # fmt: skip
            cmd[k, i] = mbar[i] * u + H
    return cmd


def test_the_tde_estimates_from_the_torque_actually_applied():
    cdt = 1e-4  # dt = control_dt: every step is a tick, and the recorded state is measured
    ctrl = control.ATDENTSM.paper()
    tmax = np.array([60.0, 60.0, 20.0])
    r = fosmc.simulate(ROBOT, ctrl, SC, dt=cdt, control_dt=cdt, drive=Drive(tau_max=tmax))
    saturated = np.abs(r.tau) >= tmax - 1e-12
    assert saturated[:, 1].sum() > 10  # the limit binds, for a while
    for applied, close in ((True, True), (False, False)):
        cmd = _atdentsm_commands(r, ctrl, cdt, applied)
        clipped = np.clip(cmd, -tmax, tmax)
        k = slice(2, len(r.time) - 1)
        agree = np.allclose(clipped[k], r.tau[k], rtol=1e-9, atol=1e-6)
        assert agree is close, f"the TDE {'did not use' if close else 'used'} " + (
            "the applied torque" if applied else "the commanded torque"
        )


def test_without_saturation_the_applied_and_commanded_torques_agree():
    r = fosmc.simulate(ROBOT, control.ATDENTSM.paper(), SC, dt=1e-4, control_dt=1e-4)
    cmd = _atdentsm_commands(r, control.ATDENTSM.paper(), 1e-4, applied=True)
    np.testing.assert_allclose(cmd[2:-1], r.tau[2:-1], rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"resolution": -1e-3}, "resolution must be finite values >= 0"),
        ({"resolution": (1e-3, np.nan)}, "resolution must be finite"),
        ({"velocity": "estimated"}, "velocity must be one of"),
        ({"cutoff": 0.0}, "cutoff must be a frequency > 0"),
        ({"cutoff": float("nan")}, "cutoff must be a frequency > 0"),
    ],
)
def test_a_bad_sensor_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Sensor(**kwargs)


def test_bad_drive_options_are_refused_before_compiling():
    c = control.SMC.paper()
    with pytest.raises(ValueError, match="sensor resolution has 2 values, the robot has 3"):
        fosmc.simulate(ROBOT, c, SC, drive=Drive(sensor=Sensor(resolution=(1e-3, 1e-3))))
    with pytest.raises(ValueError, match="delay"):
        fosmc.simulate(ROBOT, c, SC, drive=Drive(delay=2))
    with pytest.raises(TypeError, match="sensor"):
        fosmc.simulate(ROBOT, c, SC, drive=Drive(sensor={"resolution": 1e-3}))
    with pytest.raises(ValueError, match="noise on the velocity has no meaning"):
        fosmc.simulate(
            ROBOT, c, SC, drive=Drive(noise=(0.0, 1e-3), sensor=Sensor(velocity="difference"))
        )
