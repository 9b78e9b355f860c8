"""simulate() and Scenario refuse bad input clearly, before anything is compiled or allocated.

Each case was a silent wrong result or a traceback from deep inside before
(the comment on each says which); each now raises a ValueError or TypeError
that names the parameter, its value and what is expected.
"""

import dataclasses
import importlib

import numpy as np
import pytest

import fosmc
from fosmc import control, robots, scenarios
from tests._settings import as_settings

simulate_module = importlib.import_module("fosmc.sim.engine")
memory_module = importlib.import_module("fosmc.sim.memory")

ROBOT = robots.Puma560()
CTRL = control.FoFxNTSM.paper()
SC = scenarios.paper_case(2, 0.05)


@pytest.fixture(autouse=True)
def _no_loop(monkeypatch):
    """Every case here must be refused before the closed loop is built or run."""

    def refuse(*args, **kwargs):
        raise AssertionError("the compiled loop was reached")

    monkeypatch.setattr(simulate_module.cache, "loop_for", refuse)


def sim(**kw):
    args = {"robot": ROBOT, "controller": CTRL, "scenario": SC} | kw
    return fosmc.simulate(args.pop("robot"), args.pop("controller"), args.pop("scenario"),
                          **as_settings(**args))  # fmt: skip


# --- steps and horizon --------------------------------------------------------------


def test_dt_above_horizon():
    # before: a 1-sample run of 0 steps, with an RMS of the initial error
    with pytest.raises(ValueError, match=r"dt must not exceed the scenario's horizon = 0.0001 s"):
        sim(scenario=SC.replace(horizon=1e-4), dt=1e-3, control_dt=1e-3)


def test_horizon_not_a_multiple_of_dt():
    # before: the run went on to 0.0502 s
    with pytest.raises(ValueError, match=r"integer multiple of dt: 0.05015 / 0.0001 = 501.5"):
        sim(scenario=SC.replace(horizon=0.05015))


def test_horizon_that_is_a_multiple_up_to_rounding_is_accepted(monkeypatch):
    monkeypatch.undo()  # this one runs
    # the paper's law: the loop the suite compiles most, most likely in the cache already
    res = sim(controller=control.AFoFxNTSM.paper(), scenario=SC.replace(horizon=0.3), dt=1e-4)
    # 0.3 / 1e-4 = 2999.9999999999995
    assert res.time.size == 3001


# --- options ---------------------------------------------------------------------------


@pytest.mark.parametrize("tau_max", [-50.0, 0.0, np.nan, [80.0, -1.0, 60.0], [80.0, np.nan, 1.0]])
def test_bad_tau_max(tau_max):
    # before: a negative value forced tau to ±|tau_max|, 0 gave zero torque, NaN no limit
    with pytest.raises(ValueError, match=r"tau_max must lie in \(0, inf\]"):
        sim(tau_max=tau_max)


def test_tau_max_of_the_wrong_length():
    # before: numpy's "operands could not be broadcast together ..."
    with pytest.raises(ValueError, match=r"tau_max must be a number or have shape \(3,\)"):
        sim(tau_max=[1.0, 2.0])


def test_tau_max_complex():
    with pytest.raises(TypeError, match="tau_max must hold real numbers"):
        sim(tau_max=1 + 1j)


@pytest.mark.parametrize(
    ("noise", "match"),
    [
        ((-1.0, 0.0), r"noise must be >= 0"),  # before: ignored (no noise)
        ((0.0, -1e-3), r"noise must be >= 0"),
        ((np.nan, 0.0), r"noise must be finite; entry \(0,\) is nan"),  # before: ignored
        ((0.0, np.inf), r"noise must be finite"),
        ((0.0, 0.0, 0.0), r"noise must be 2 standard deviations .* shape \(3,\)"),  # numpy error
        (1e-3, r"noise must be 2 standard deviations"),
    ],
)
def test_bad_noise(noise, match):
    with pytest.raises(ValueError, match=match):
        sim(noise=noise)


@pytest.mark.parametrize("name", ["q_bound", "tau_bound"])
@pytest.mark.parametrize("value", [np.nan, 0.0, -1.0, -np.inf])
def test_bad_bounds(name, value):
    # before: NaN silently disabled the check; <= 0 "diverged" at t = 0
    with pytest.raises(ValueError, match=rf"{name} must lie in \(0, inf\]"):
        sim(**{name: value})


@pytest.mark.parametrize("seed", [1.5, 3.0, "3", None, True])
def test_seed_not_an_integer(seed):
    # before: 1.5 silently became 1
    with pytest.raises(TypeError, match="seed must be an integer"):
        sim(seed=seed)


@pytest.mark.parametrize("seed", [-1, 2**32])
def test_seed_out_of_range(seed):
    # before: the compiled generator's 32-bit seed wrapped: 2**32 gave the noise of seed 0
    with pytest.raises(ValueError, match=r"seed must lie in \[0, 4294967295\]"):
        sim(seed=seed)


def test_numpy_integer_seed_is_accepted(monkeypatch):
    monkeypatch.undo()
    a = sim(seed=np.int64(3), noise=(1e-4, 0.0))
    b = sim(seed=3, noise=(1e-4, 0.0))
    np.testing.assert_array_equal(a.q, b.q)


# --- the arguments' types -----------------------------------------------------------


@pytest.mark.parametrize(
    ("arg", "value", "match"),
    [
        ("robot", None, r"robot must be a fosmc.robots.Manipulator, got None"),
        ("robot", "puma560", r"robot must be a fosmc.robots.Manipulator, got 'puma560'"),
        ("controller", None, r"controller must be a fosmc.control.Controller, got None"),
        ("controller", control.AFoFxNTSM, r"controller must be a fosmc.control.Controller"),
        ("scenario", None, r"scenario must be a fosmc.scenarios.Scenario, got None"),
        ("scenario", 2, r"scenario must be a fosmc.scenarios.Scenario, got 2"),
        ("nominal", "puma", r"nominal must be a fosmc.robots.Manipulator or None, got 'puma'"),
    ],
)
def test_wrong_argument_types(arg, value, match):
    # before: AttributeError: 'NoneType' object has no attribute 'n_dof' (or 'lower')
    with pytest.raises(TypeError, match=match):
        sim(**{arg: value})


class _NaNPuma(robots.Puma560):
    """A model whose compiled parameters hold a NaN (e.g. a bad user model)."""

    def kernel(self):
        k = super().kernel()
        p = k.params.copy()
        p[4] = np.nan
        return k._replace(params=p)


def test_robot_parameters_must_be_finite():
    with pytest.raises(ValueError, match=r"robot parameters .* must be finite; entry \(4,\)"):
        sim(robot=_NaNPuma())


def test_nominal_parameters_must_be_finite():
    with pytest.raises(ValueError, match=r"nominal parameters .* must be finite; entry \(4,\)"):
        sim(nominal=_NaNPuma())


@dataclasses.dataclass(frozen=True)
class _NaNLowering(control.FoFxNTSM):
    """A controller whose lowering puts a NaN into one of the arrays the law reads."""

    which: str = "gains"

    def lower(self, n_dof, control_dt, horizon):
        k = super().lower(n_dof, control_dt, horizon)
        if self.which == "ops":
            state = list(k.ops.state)
            state[1] = np.asarray(state[1], float).copy()
            state[1][0] = np.nan
            return k._replace(ops=k.ops._replace(state=tuple(state)))
        if self.which == "gains":
            return k._replace(gains=k.gains._replace(delta1=np.nan))
        a = getattr(k, self.which).copy()
        a[0] = np.nan
        return k._replace(**{self.which: a})


@pytest.mark.parametrize(
    ("which", "match"),
    [("gains", r"gains \(controller.lower\(\).gains\) must be finite"),
     ("adapt", r"initial state \(controller.lower\(\).adapt\) must be finite"),
     ("ops", r"operator state \(controller.lower\(\).ops.state\[1\]\) must be finite")],
)  # fmt: skip
def test_controller_arrays_must_be_finite(which, match):
    with pytest.raises(ValueError, match=match):
        sim(controller=_NaNLowering(which=which))


# --- the scenario's arrays ----------------------------------------------------------


def test_empty_q0():
    # before: accepted, then a run on 0 joints
    with pytest.raises(ValueError, match=r"q0 must be a non-empty vector, .* got shape \(0,\)"):
        SC.replace(q0=np.zeros(0), qd0=np.zeros(0))


@pytest.mark.parametrize("field", ["q0", "qd0"])
def test_non_finite_initial_state(field):
    # before: a NaN in qd0 was accepted (only q0 was checked)
    bad = np.array([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match=rf"{field} must be finite; entry \(1,\)"):
        SC.replace(**{field: bad})


def test_qd0_of_another_shape():
    with pytest.raises(ValueError, match=r"qd0 must have the shape of q0, \(3,\), got \(2,\)"):
        SC.replace(qd0=np.zeros(2))


@pytest.mark.parametrize("size", [0, 3, 9, 11])
def test_reference_params_of_the_wrong_length(size):
    # before: read out of bounds in compiled code (a NaN torque, or a wrong RMS)
    with pytest.raises(
        ValueError,
        match=rf"reference_params of sinusoid_reference must hold 10 values .*, got {size}$",
    ):
        SC.replace(reference_params=np.ones(size))


@pytest.mark.parametrize("size", [0, 1, 3])
def test_external_params_of_the_wrong_length(size):
    # before: size 1 ran and returned a wrong RMS, with p[1] read out of bounds
    with pytest.raises(
        ValueError, match=rf"external_params of paper_external must hold 2 values .*, got {size}"
    ):
        SC.replace(external_params=np.ones(size))


def test_paper_external_needs_three_joints():
    # before: accepted; the compiled function writes out[2] of a 2-vector
    with pytest.raises(ValueError, match="paper_external is written for 3 joints, but q0 has 2"):
        scenarios.Scenario(scenarios.sinusoid_reference, np.ones(7), scenarios.paper_external,
                           np.ones(2), np.zeros(2), np.zeros(2), 1.0)  # fmt: skip


def test_joint_sinusoid_params_follow_the_joint_count():
    sc = scenarios.joint_sinusoid(6)
    assert sc.reference_params.size == 1 + 3 * 6
    with pytest.raises(ValueError, match="must hold 19 values"):
        sc.replace(reference_params=np.ones(10))
    sc.replace(external_params=np.zeros(0))  # no_external reads none: any length


@pytest.mark.parametrize("field", ["reference_params", "external_params"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_params(field, bad):
    # before: NaN in external_params gave "inertia matrix is not positive definite"
    p = getattr(SC, field).copy()
    p[1] = bad
    with pytest.raises(ValueError, match=rf"{field} must be finite; entry \(1,\)"):
        SC.replace(**{field: p})


def test_params_changed_in_place_are_caught_by_simulate():
    sc = scenarios.paper_case(2, 0.05)
    sc.external_params[0] = np.nan  # after the scenario was checked
    with pytest.raises(ValueError, match=r"external_params must be finite"):
        sim(scenario=sc)


def test_params_must_be_a_vector():
    with pytest.raises(ValueError, match=r"external_params must be a vector, .* shape \(1, 2\)"):
        SC.replace(external_params=np.ones((1, 2)))


def test_complex_params():
    with pytest.raises(TypeError, match="reference_params must hold real numbers"):
        SC.replace(reference_params=SC.reference_params + 1j)


@pytest.mark.parametrize("field", ["reference", "external"])
def test_functions_must_be_compiled(field):
    # before: None or a Python function was accepted; numba failed when the loop compiled
    with pytest.raises(TypeError, match=rf"{field} must be a numba-compiled function"):
        SC.replace(**{field: None})
    with pytest.raises(TypeError, match=rf"{field} must be a numba-compiled function"):
        SC.replace(**{field: lambda *a: None})


def test_user_function_can_declare_its_params():
    from numba import njit

    @njit
    def ramp(t, p, q, qd, qdd):
        for i in range(q.shape[0]):
            q[i], qd[i], qdd[i] = p[i] * t, p[i], 0.0

    scenarios.register_params(ramp, lambda n: n, layout="[slope (n)]")
    ok = scenarios.Scenario(ramp, np.ones(2), scenarios.no_external, [], np.zeros(2),
                            np.zeros(2), 1.0)  # fmt: skip
    assert ok.n_dof == 2
    with pytest.raises(ValueError, match=r"reference_params of ramp must hold 2 values \[slope"):
        ok.replace(reference_params=np.ones(1))


def test_unregistered_user_function_is_only_checked_for_finiteness():
    from numba import njit

    @njit
    def zero_ref(t, p, q, qd, qdd):
        q[:] = 0.0
        qd[:] = 0.0
        qdd[:] = 0.0

    sc = scenarios.Scenario(zero_ref, np.ones(5), scenarios.no_external, [], np.zeros(3),
                            np.zeros(3), 1.0)  # fmt: skip
    assert sc.reference_params.size == 5
    with pytest.raises(ValueError, match="reference_params must be finite"):
        sc.replace(reference_params=np.array([np.nan]))


# --- memory --------------------------------------------------------------------------


def test_horizon_whose_arrays_cannot_fit_is_refused_with_the_bytes():
    # before: MemoryError: Unable to allocate 72.8 TiB
    with pytest.raises(ValueError) as info:
        sim(scenario=SC.replace(horizon=1e9))
    msg = str(info.value)
    assert "10000000000000 steps" in msg
    need = (10**13 + 1) * (5 * 3 + 1) * 8
    assert f"need {need} bytes" in msg and "physical memory" in msg
    assert "shorten the horizon or raise dt" in msg


def test_memory_cap_without_sysconf(monkeypatch):
    def no_sysconf(name):
        raise ValueError(name)

    monkeypatch.setattr(memory_module.os, "sysconf", no_sysconf)
    with pytest.raises(ValueError, match=r"more than the 4294967296 bytes .*fixed cap"):
        sim(scenario=SC.replace(horizon=1e4))  # 1e8 steps: 12.8 GB


def test_memory_check_counts_the_adaptive_estimates(monkeypatch):
    monkeypatch.setattr(simulate_module, "memory_limit", lambda: (16 * 8 * 501, "a test cap"))
    # 500 steps, n = 3: 501 rows of 16 floats fit; with AFoFxNTSM's 3 estimates they do not
    with pytest.raises(ValueError, match=r"one run may take \(a test cap\)"):
        sim(controller=control.AFoFxNTSM.paper())
