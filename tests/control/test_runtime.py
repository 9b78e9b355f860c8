"""The controller outside the simulator: Runtime.step is the simulator's tick, and resumable."""

import numpy as np
import pytest
from numba import njit

import fosmc
from fosmc import control, robots, scenarios
from fosmc.control.runtime import Runtime, Snapshot
from tests._tiers import every_controller

ROBOT = robots.Puma560()


def assert_equal_but_for_rounding(actual, desired, scale_rtol=1e-12):
    """Equal but for rounding: every |Δ| ≤ scale_rtol · max|desired| of its column.

    The simulator's loop and ``Runtime.step`` (or a user's njit loop) are
    compiled apart, with fastmath reassociation and contraction
    (``fosmc.fractional.compiled.FASTMATH``), so LLVM may order a sum or fuse a
    multiply-add differently in each, by CPU. On the development machine the
    two agree to the bit; on CI's CPU they differed in the last bits (measured
    there: at most 9.1e-13 N m on torques of 1e4 N m, 5.3e-15 element-wise
    relative). A logic error (a tick late, a state not carried) moves the
    torque by 1e-3 of its scale or more.
    """
    actual, desired = np.asarray(actual), np.asarray(desired)
    assert actual.shape == desired.shape
    scale = np.max(np.abs(desired), axis=0)
    assert np.all(scale > 0)
    assert np.all(np.abs(actual - desired) <= scale_rtol * scale), np.max(
        np.abs(actual - desired) / scale
    )


def user_loop(robot, ctrl, sc, dt, control_dt):
    """A user's own loop in Python: RK4 at dt on the plant's kernel, rt.step every control_dt."""
    rt = ctrl.runtime(robot, control_dt=control_dt, horizon=sc.horizon)
    k = robot.kernel()
    fwd, mb, p = k.forward_dynamics(), k.mass_bias, k.params
    n, steps, ratio = robot.n_dof, round(sc.horizon / dt), round(control_dt / dt)
    M, h, L, tx = np.zeros((n, n)), np.zeros(n), np.zeros((n, n)), np.zeros(n)
    qr, qdr, qddr = np.zeros(n), np.zeros(n), np.zeros(n)
    q, qd, tau = sc.q0.astype(float).copy(), sc.qd0.astype(float).copy(), np.zeros(n)

    def accel(t, qq, vv):
        sc.external(t, qq, vv, sc.external_params, tx)
        tx[:] += tau
        out = np.zeros(n)
        fwd(mb, p, qq, vv, tx, M, h, L, out)
        return out

    Q = np.empty((steps + 1, n))
    for i in range(steps + 1):
        t = i * dt
        if i % ratio == 0 and i < steps:
            sc.reference(t, sc.reference_params, qr, qdr, qddr)
            tau = rt.step(q, qd, qr, qdr, qddr)
        Q[i] = q
        if i == steps:
            break
        kq, kv = np.zeros((4, n)), np.zeros((4, n))
        qt, vt = q.copy(), qd.copy()
        for st, c in enumerate((0.0, 0.5, 0.5, 1.0)):
            kv[st] = accel(t + c * dt, qt, vt)
            kq[st] = vt
            if st < 3:
                cn = 1.0 if st == 2 else 0.5
                qt, vt = q + cn * dt * kq[st], qd + cn * dt * kv[st]
        q = q + dt / 6.0 * (kq[0] + 2.0 * kq[1] + 2.0 * kq[2] + kq[3])
        qd = qd + dt / 6.0 * (kv[0] + 2.0 * kv[1] + 2.0 * kv[2] + kv[3])
    return Q, rt


@pytest.mark.parametrize(
    ("name", "case", "horizon"),
    [
        ("AFoFxNTSM", 2, 0.15),
        pytest.param("FoFxNTSM", 1, 0.15, marks=pytest.mark.slow),  # in .ci/run's slow step
        ("SMC", 2, 0.15),
        ("ATDENTSM", 2, 0.05),
    ],
)
def test_a_users_loop_around_step_is_the_simulator(name, case, horizon):
    """The same trajectory to 1e-12 over 0.15 s (the Python RK4 rounds differently).

    ATDENTSM's closed loop amplifies a rounding difference fast (its TDE
    differentiates q̇ over one period): measured, the two runs agree exactly
    to 0.05 s, to 7e-11 rad at 0.1 s and 5e-5 rad at 0.2 s. Its tick itself is
    the simulator's to rounding (the replay test below), so its loop is
    compared over 0.05 s.
    """
    ctrl = control.get(name).paper()
    sc = scenarios.paper_case(case, horizon)
    ref = fosmc.simulate(ROBOT, ctrl, sc, dt=1e-4, control_dt=1e-3)
    Q, rt = user_loop(ROBOT, ctrl, sc, 1e-4, 1e-3)
    assert np.max(np.abs(Q - ref.q)) < 1e-12
    assert np.max(np.abs(ref.q - ref.q[0])) > 1e-3  # the arm moved: the check is not empty
    if ref.adaptive.size:
        np.testing.assert_allclose(rt.adaptive, ref.adaptive[-1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ["AFoFxNTSM", "ATDENTSM", "FoFxNTSM", "SMC"])
def test_each_tick_replayed_gives_the_simulators_torque(name):
    """Fed the simulator's measured states, step returns its torques, to rounding."""
    ctrl = control.get(name).paper()
    sc = scenarios.paper_case(2, 0.2)
    ref = fosmc.simulate(ROBOT, ctrl, sc, dt=1e-4, control_dt=1e-3)
    rt = ctrl.runtime(ROBOT, control_dt=1e-3, horizon=0.2)
    ticks = np.arange(0, len(ref.time) - 1, 10)
    qr, qdr, qddr = sc.reference_at(ref.time[ticks])
    taus = np.array([rt.step(ref.q[k], ref.qd[k], qr[i], qdr[i], qddr[i])
                     for i, k in enumerate(ticks)])  # fmt: skip
    assert_equal_but_for_rounding(taus, ref.tau[ticks])
    assert np.ptp(taus) > 0


def _drive(rt, steps, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        q, qd = rng.normal(0, 0.2, 3), rng.normal(0, 0.5, 3)
        out.append(rt.step(q, qd, np.zeros(3), np.zeros(3), np.zeros(3)))
    return np.array(out)


def test_snapshot_and_restore_resume_bit_for_bit():
    rt = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    _drive(rt, 50, seed=1)
    snap = rt.snapshot()
    first = _drive(rt, 100, seed=2)
    adapt = rt.adaptive
    rt.restore(snap)
    assert rt.ticks == 50
    again = _drive(rt, 100, seed=2)
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(rt.adaptive, adapt)
    rt.reset()
    fresh = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    np.testing.assert_array_equal(_drive(rt, 30, seed=3), _drive(fresh, 30, seed=3))
    assert isinstance(snap, Snapshot)
    other = control.ATDENTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    with pytest.raises(ValueError, match="another controller"):
        other.restore(snap)


@pytest.mark.parametrize("name", every_controller(control.available()))
def test_every_registered_controller_has_a_runtime_that_steps(name):
    rt = control.get(name).paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    out = np.empty(3)
    q, qd = np.array([-0.2, 0.1, 0.3]), np.array([0.1, -0.2, 0.05])
    tau = rt.step(q, qd, np.zeros(3), np.zeros(3), np.zeros(3), out=out)
    assert tau is out and np.all(np.isfinite(out)) and np.any(out != 0)
    assert isinstance(rt, Runtime) and rt.ticks == 1


def test_the_applied_torque_reaches_the_tde():
    """ATDENTSM's Ĥ = τ(t-L) - M̄ q̈(t-L): a different applied torque moves the next command."""
    ctrl = control.ATDENTSM.paper()
    a, b = (ctrl.runtime(ROBOT, control_dt=1e-3, horizon=1.0) for _ in range(2))
    q, z = np.array([-0.2, 0.1, 0.3]), np.zeros(3)
    t1 = a.step(q, z, z, z, z)
    np.testing.assert_array_equal(b.step(q, z, z, z, z), t1)
    clipped = np.clip(t1, -5.0, 5.0)
    ta = a.step(q, z, z, z, z)  # default: the command it returned
    tb = b.step(q, z, z, z, z, applied=clipped)
    np.testing.assert_allclose(tb - ta, clipped - t1, rtol=1e-12, atol=1e-9)  # Ĥ moved by it


def test_the_kernel_runs_inside_a_users_njit_loop():
    rt = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    twin = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    kernel = rt.kernel

    @njit
    def loop(st, qs, out):
        z = np.zeros(3)
        for k in range(qs.shape[0]):
            status = kernel(st, qs[k], z, z, z, z)
            if status != 0:
                return status
            out[k] = st.tau
        return 0

    qs = np.random.default_rng(4).normal(0, 0.2, (40, 3))
    out = np.empty((40, 3))
    assert loop(rt.state, qs, out) == 0
    expect = np.array([twin.step(qk, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
                       for qk in qs])  # fmt: skip
    assert_equal_but_for_rounding(out, expect)
    bad = qs.copy()
    bad[3, 1] = np.nan
    assert loop(twin.state, bad, out) == 20  # BAD_VALUE + 0 (q)


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "match"),
    [
        ((np.zeros(2),), {}, ValueError, r"q must have shape \(3,\)"),
        ((np.zeros(3), np.zeros(4)), {}, ValueError, r"qd must have shape \(3,\)"),
        ((np.array([0.0, np.nan, 0.0]),), {}, ValueError, "q must be finite"),
        ((np.zeros(3), np.zeros(3), np.array([np.inf, 0, 0])), {}, ValueError,
         "q_ref must be finite"),
        ((np.zeros((3, 1)),), {}, ValueError, "q must be 1-D"),
        (("abc",), {}, TypeError, "q must be an array of real numbers"),
        ((np.zeros(3, complex),), {}, TypeError, "q must be real"),
        ((), {"applied": np.zeros(2)}, ValueError, r"applied must have shape \(3,\)"),
        ((), {"applied": np.full(3, np.nan)}, ValueError, "applied must be finite"),
        ((), {"out": np.zeros(3, np.float32)}, ValueError, "out must be a float64 array"),
    ],
)  # fmt: skip
def test_bad_inputs_give_clear_errors_and_change_nothing(args, kwargs, exc, match):
    rt = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    twin = control.AFoFxNTSM.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    full = list(args) + [np.zeros(3)] * (5 - len(args))
    with pytest.raises(exc, match=match):
        rt.step(*full, **kwargs)
    if "out" not in kwargs:  # a refused step leaves the state as it was
        assert rt.ticks == 0
    z = np.zeros(3)
    q = np.array([-0.2, 0.1, 0.3])
    np.testing.assert_array_equal(rt.step(q, z, z, z, z), twin.step(q, z, z, z, z))


def test_lists_are_accepted_and_bad_construction_is_refused():
    rt = control.SMC.paper().runtime(ROBOT, control_dt=1e-3, horizon=1.0)
    tau = rt.step([0.1, 0.0, 0.0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    assert tau.shape == (3,) and np.all(np.isfinite(tau))
    with pytest.raises(ValueError, match="control_dt"):
        control.SMC.paper().runtime(ROBOT, control_dt=-1.0, horizon=1.0)
    with pytest.raises(TypeError, match="robot"):
        control.SMC.paper().runtime("puma", control_dt=1e-3, horizon=1.0)
    with pytest.raises(ValueError, match="nominal model has 2 joints"):
        control.SMC.paper().runtime(ROBOT, 1e-3, 1.0, nominal=robots.TwoLinkPlanar())


def test_a_run_past_the_horizon_warns_once():
    rt = control.SMC.paper().runtime(ROBOT, control_dt=0.1, horizon=0.25)
    z = np.zeros(3)
    with pytest.warns(RuntimeWarning, match="past its horizon"):
        for _ in range(5):
            rt.step(z, z, z, z, z)
