"""The runtime's kernel never reads past an array, and a refused call changes nothing (issue 27).

A compiled kernel reads its arrays without bounds checks: a state of other
shapes must be refused (status ``BAD_STATE``) before anything is read. And
``step``, ``restore`` and ``reset`` validate everything before they change
anything.
"""

import warnings

import numpy as np
import pytest
from numba import njit

from fosmc import control, robots
from fosmc.control.runtime import Snapshot
from fosmc.sim import tick as tk

ROBOT = robots.Puma560()
Z = np.zeros(3)
Q = np.array([-0.2, 0.1, 0.3])


def runtime(name="AFoFxNTSM", robot=ROBOT, horizon=1.0, **gains):
    return control.get(name).paper().replace(**gains).runtime(robot, 1e-3, horizon)


@njit
def _call(kernel, st, q):
    z = np.zeros(q.shape[0])
    return kernel(st, q, z, z, z, z)


def _frozen(st):
    """Copies of every array of a TickState, to tell that nothing was written."""
    return [a.copy() for a in (st.adapt, st.tau, st.s, st.Mn, st.hn, st.meta, *st.ops.state)]


def _same(before, st):
    after = _frozen(st)
    return all(np.array_equal(a, b) for a, b in zip(before, after, strict=True))


@pytest.mark.parametrize(
    "change",
    [
        lambda st: st._replace(Mn=np.zeros((1, 1))),  # the audit's case: heap corruption
        lambda st: st._replace(hn=np.zeros(2)),
        lambda st: st._replace(scratch=np.zeros((5, 1))),
        lambda st: st._replace(scratch=np.zeros((2, 3))),
        lambda st: st._replace(nominal=st.nominal[:5]),
        lambda st: st._replace(adapt=st.adapt[:1]),
        lambda st: st._replace(ops=st.ops._replace(state=(st.ops.state[0][:2], *st.ops.state[1:]))),
        lambda st: st._replace(
            ops=st.ops._replace(const=(st.ops.const[0][:-1], *st.ops.const[1:]))
        ),
        lambda st: st._replace(meta=st.meta[:2]),
    ],
)
def test_the_kernel_refuses_a_state_of_other_shapes_and_touches_nothing(change):
    rt = runtime()
    bad = change(rt.state)
    before = _frozen(bad)
    assert _call(rt.kernel, bad, Q) == tk.BAD_STATE
    assert _same(before, bad)
    assert rt.ticks == 0
    assert _call(rt.kernel, rt.state, Q) == tk.OK  # the runtime's own state is fine


def test_another_robots_state_is_refused_by_the_kernel():
    """A 2-joint arm's state handed to the PUMA's kernel (and back): no read past the ends."""
    puma, planar = runtime("SMC"), runtime("SMC", robots.TwoLinkPlanar())
    for kernel, st, q in ((puma.kernel, planar.state, np.zeros(2)),
                          (planar.kernel, puma.state, Q)):  # fmt: skip
        before = _frozen(st)
        assert _call(kernel, st, q) == tk.BAD_STATE
        assert _same(before, st)


def test_steps_of_the_kernel_in_a_users_njit_loop_count_in_ticks():
    rt = runtime("SMC")
    kernel = rt.kernel

    @njit
    def loop(st, steps):
        z = np.zeros(3)
        for _ in range(steps):
            kernel(st, z, z, z, z, z)

    loop(rt.state, 7)
    rt.step(Z, Z, Z, Z, Z)
    assert rt.ticks == 8
    assert rt.snapshot().ticks == 8
    rt.reset()
    assert rt.ticks == 0


def test_a_refused_step_with_applied_leaves_the_torque_as_it_was():
    """The audit: a bad q after ``applied=`` left state.tau set to the applied torque."""
    rt = runtime("ATDENTSM")
    rt.step(Q, Z, Z, Z, Z)
    tau = rt.state.tau.copy()
    for bad in ("abc", [True, False, True], np.ma.masked_array(Q, [0, 1, 0])):
        with pytest.raises(TypeError, match="q must be"):
            rt.step(bad, Z, Z, Z, Z, applied=np.full(3, 7.0))
        np.testing.assert_array_equal(rt.state.tau, tau)
    with pytest.raises(ValueError, match="applied must be finite"):
        rt.step(Q, Z, Z, Z, Z, applied=[0.0, np.inf, 0.0])
    np.testing.assert_array_equal(rt.state.tau, tau)
    assert rt.ticks == 1


def test_a_read_only_out_is_refused_before_the_law_advances():
    rt, twin = runtime(), runtime()
    out = np.zeros(3)
    out.setflags(write=False)
    with pytest.raises(ValueError, match="writable"):
        rt.step(Q, Z, Z, Z, Z, out=out)
    assert rt.ticks == 0
    np.testing.assert_array_equal(rt.step(Q, Z, Z, Z, Z), twin.step(Q, Z, Z, Z, Z))


@pytest.mark.parametrize(
    ("arg", "match"),
    [
        (np.array([True, False, True]), "booleans"),
        (np.ma.masked_array(Q, [0, 1, 0]), "masked array"),
        (np.array(["a", "b", "c"]), "real numbers"),
    ],
)
def test_bools_and_masked_arrays_are_no_states(arg, match):
    rt = runtime("SMC")
    with pytest.raises(TypeError, match=match):
        rt.step(Q, arg, Z, Z, Z)
    assert rt.ticks == 0


def _changed(snap, **kw):
    return Snapshot(**{**snap.__dict__, **kw})


@pytest.mark.parametrize(
    ("edit", "exc", "match"),
    [
        (lambda s: _changed(s, tau=np.zeros(2)), ValueError, "tau has shape"),
        (lambda s: _changed(s, s=np.full(3, np.nan)), ValueError, "snap.s must be finite"),
        (lambda s: _changed(s, state=(np.full_like(s.state[0], np.nan), *s.state[1:])),
         ValueError, r"snap.state\[0\] must be finite"),
        (lambda s: _changed(s, adapt=np.array([np.inf, 0.0, 0.0])[: s.adapt.size]), ValueError,
         "snap.adapt must be finite"),
        (lambda s: _changed(s, ticks=-1), ValueError, "snap.ticks must lie in"),
        (lambda s: _changed(s, ticks=2.5), TypeError, "snap.ticks must be an integer"),
        (lambda s: _changed(s, ticks=True), TypeError, "snap.ticks must be an integer"),
        (lambda s: _changed(s, of=""), ValueError, "another controller"),
    ],
)  # fmt: skip
def test_restore_checks_everything_before_it_changes_anything(edit, exc, match):
    rt = runtime()
    for _ in range(5):
        rt.step(Q, Z, Z, Z, Z)
    good = rt.snapshot()
    for _ in range(3):
        rt.step(Q, 0.1 + Z, Z, Z, Z)
    before, ticks = _frozen(rt.state), rt.ticks
    with pytest.raises(exc, match=match):
        rt.restore(edit(good))
    assert _same(before, rt.state) and rt.ticks == ticks  # not half restored
    rt.restore(good)
    assert rt.ticks == 5


def test_a_snapshot_of_another_controller_with_the_same_shapes_is_refused():
    a, b = runtime(), runtime(delta1=7.0)
    assert [x.shape for x in a.snapshot().state] == [x.shape for x in b.snapshot().state]
    with pytest.raises(ValueError, match="another controller"):
        b.restore(a.snapshot())
    c = runtime(horizon=2.0)
    with pytest.raises(ValueError, match="another controller"):
        c.restore(a.snapshot())


def test_reset_gives_the_past_horizon_warning_again():
    rt = control.SMC.paper().runtime(ROBOT, control_dt=0.1, horizon=0.25)
    for _ in range(2):
        with pytest.warns(RuntimeWarning, match="past its horizon"):
            for _ in range(4):
                rt.step(Z, Z, Z, Z, Z)
        rt.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rt.step(Z, Z, Z, Z, Z)  # back within the horizon: no warning


@pytest.mark.parametrize(
    ("kw", "exc", "match"),
    [
        ({"control_dt": True}, TypeError, "control_dt must be a real number"),
        ({"horizon": True}, TypeError, "horizon must be a real number"),
        ({"control_dt": 0.01, "horizon": 0.005}, ValueError,
         "horizon must be at least one control period"),
    ],
)  # fmt: skip
def test_bad_periods_are_refused(kw, exc, match):
    args = {"control_dt": 1e-3, "horizon": 1.0, **kw}
    with pytest.raises(exc, match=match):
        control.SMC.paper().runtime(ROBOT, **args)
