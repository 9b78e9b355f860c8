"""Bad inputs give clear errors, before anything runs."""

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import fosmc  # noqa: E402
from fosmc import control, robots, scenarios  # noqa: E402
from fosmc.mujoco import load, robot_from_model  # noqa: E402
from tests._settings import as_settings  # noqa: E402


def simulate(*args, **kwargs):
    """``fosmc.simulate`` on the MuJoCo engine."""
    return fosmc.simulate(*args, engine="mujoco", **kwargs)


CTRL = control.get("ComputedTorquePD").paper()
PUMA = robots.puma560_corke(3)
SC = scenarios.joint_sinusoid(3, horizon=0.1)


def _hinge(extra="", joint='type="hinge"'):
    return mujoco.MjModel.from_xml_string(
        f'<mujoco><option {extra}/><worldbody><body><joint name="j" {joint} axis="0 1 0"/>'
        '<inertial pos="0.1 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body></worldbody>'
        "</mujoco>"
    )


@pytest.mark.parametrize(
    ("kwargs", "err", "match"),
    [
        ({"controller": "SMC"}, TypeError, "controller must be"),
        ({"scenario": None}, TypeError, "scenario must be"),
        ({"dt": 0.0}, ValueError, r"dt must lie in \(0, inf\)"),
        ({"dt": np.nan}, ValueError, r"dt must lie in \(0, inf\), got nan"),
        ({"dt": True}, TypeError, "dt must be a real number"),
        ({"control_dt": 1.5e-4}, ValueError, "integer multiple of dt"),
        ({"dt": 2e-3, "control_dt": 1e-3}, ValueError, "must not exceed control_dt"),
        ({"scenario": scenarios.joint_sinusoid(2, horizon=0.1)}, ValueError, "2 joints"),
        ({"scenario": SC.replace(horizon=0.10005)}, ValueError, "integer multiple of dt"),
        ({"tau_max": 0.0}, ValueError, "tau_max must lie in"),
        ({"tau_max": np.ones(2)}, ValueError, "tau_max must be a number or have shape"),
        ({"delay": 2}, ValueError, "delay"),
        ({"q_bound": -1.0}, ValueError, "q_bound"),
        ({"nominal": robots.puma560_corke(6)}, ValueError, "nominal model has 6 joints"),
    ],
)
def test_bad_arguments(kwargs, err, match):
    args = {"model": PUMA, "controller": CTRL, "scenario": SC, **kwargs}
    with pytest.raises(err, match=match):
        simulate(args.pop("model"), args.pop("controller"), args.pop("scenario"),
                 **as_settings(**args))  # fmt: skip


@pytest.mark.parametrize(
    ("model", "err", "match"),
    [
        (robots.Puma560(), TypeError, "lumped inertial constants"),
        (42, TypeError, "model must be a fosmc robot, a mujoco.MjModel or the path"),
        ("/no/such/file.xml", FileNotFoundError, "no such file"),
        ("/no/such/arm.urdf", FileNotFoundError, "no such file"),
    ],
)
def test_bad_models(model, err, match):
    with pytest.raises(err, match=match):
        load(model)


def test_a_file_mujoco_refuses_names_the_file(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='hinge'/></body></worldbody>")
    with pytest.raises(ValueError, match=r"bad\.xml: MuJoCo cannot load it"):
        load(bad)


@pytest.mark.parametrize(
    ("model", "match"),
    [
        (lambda: _hinge(joint='type="ball"'), "is a mjJNT_BALL; fosmc's arms have hinge joints"),
        (lambda: _hinge(joint='type="hinge" stiffness="3"'), "jnt_stiffness of joint 'j'"),
        (lambda: _hinge(joint='type="hinge" frictionloss="0.2"'),
         "dof_frictionloss of joint 'j' is 0.2: MuJoCo's dry friction is a constraint"),
        (lambda: _hinge(extra='density="1.2"'), "fluid forces"),
    ],
)  # fmt: skip
def test_what_fosmc_cannot_describe_is_refused(model, match):
    with pytest.raises(ValueError, match=match):
        robot_from_model(model())


def test_the_callers_model_is_not_changed():
    m = _hinge()
    m.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    plant = load(m, dt=1e-3)
    assert m.opt.integrator == int(mujoco.mjtIntegrator.mjINT_EULER) and m.opt.disableflags == 0
    assert plant.model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_RK4)
    assert plant.model.opt.timestep == 1e-3


def test_disabled_gravity_and_damping_are_read_as_such():
    m = mujoco.MjModel.from_xml_string(
        '<mujoco><option><flag gravity="disable" damper="disable"/></option><worldbody><body>'
        '<joint name="j" type="hinge" axis="0 1 0" damping="2"/><inertial pos="0.1 0 0" '
        'mass="1" diaginertia="0.1 0.1 0.1"/></body></worldbody></mujoco>'
    )
    plant = load(m)
    assert np.all(plant.robot.gravity_vector == 0) and np.all(plant.robot.viscous == 0)
    sc = scenarios.joint_sinusoid(1, horizon=0.05, initial_error=0.0, amplitude=0.0)
    res = simulate(plant, control.get("ComputedTorquePD").paper(), sc)
    assert np.max(np.abs(res.q)) < 1e-12  # at rest, no gravity and no torque: it stays
