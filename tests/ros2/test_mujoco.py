"""``fosmc ros2 plant --engine mujoco``: the MuJoCo plant node is simulate(engine="mujoco").

The node's plant steps MuJoCo as the mujoco engine does: ``mj_step`` with
MuJoCo's RK4 at ``dt``, ``d.time`` set to the engine's step time before each
step, the held torque in ``qfrc_applied``, and τ_f + τ_d − T_c sign(q̇) added to
``qfrc_passive`` at every RK4 stage by MuJoCo's passive callback, the same sum
in the same order. So the lock-step loop over DDS equals
``fosmc.simulate(..., engine="mujoco")`` to the bit (measured: 0 rad); the
bound is 1e-9 rad. The callback is MuJoCo's, global to the process: the plant
installs its own only around its own steps.
"""

import numpy as np
import pytest

import fosmc
from fosmc import control, robots, scenarios
from fosmc.ros2 import PlantModel
from fosmc.ros2.config import load_robot, load_scenario
from fosmc.sim import Drive

mujoco = pytest.importorskip("mujoco")


def _driven(model: PlantModel, ref) -> np.ndarray:
    """The model's positions at every control period under ``ref``'s torques (ratio 10)."""
    qs = [model.q.copy()]
    for k in range(len(ref.time[::10]) - 1):
        model.advance(ref.tau[10 * k])
        qs.append(model.q.copy())
    return np.array(qs)


def test_mujoco_plant_model_is_the_mujoco_engine_and_keeps_its_forces_to_itself():
    """τ_f + τ_d at every stage as the engine adds them; a second plant does not get them."""
    arm, horizon = robots.puma560_corke(3), 0.05
    before = mujoco.get_mjcb_passive()
    forced = scenarios.paper_case(2, horizon)  # τ_f + τ_d: the passive callback runs
    free = scenarios.joint_sinusoid(3, horizon=horizon)  # none: no callback
    a = PlantModel(arm, forced, 1e-4, 1e-3, engine="mujoco")
    b = PlantModel(arm, free, 1e-4, 1e-3, engine="mujoco")  # made after a, stepped after it
    errors, callbacks = [], []
    for sc, model in ((forced, a), (free, b)):
        ref = fosmc.simulate(arm, control.SMC.paper(), sc, dt=1e-4, control_dt=1e-3,
                             engine="mujoco")  # fmt: skip
        assert np.ptp(ref.q) > 1e-2
        errors.append(np.max(np.abs(_driven(model, ref) - ref.q[::10])))
        callbacks.append(mujoco.get_mjcb_passive())
    assert max(errors) <= 1e-12, errors  # measured: 0 and 0
    assert callbacks == [before, before]  # put back after each control period


def test_mujoco_plant_refuses_the_akb_puma_in_one_line(nodes):
    p = nodes.start("plant", engine="mujoco", robot="puma560", horizon=0.05)
    assert nodes.wait(p) == 2
    lines = nodes.output(p).strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("fosmc: error: engine 'mujoco' needs a robot with links"), lines
    assert "puma560-urdf" in lines[0]


@pytest.mark.slow  # 15 s: two processes, MuJoCo and the reference run; in .ci/run's slow step
def test_lockstep_over_dds_with_the_mujoco_plant_is_simulate_mujoco(nodes, tmp_path):
    """AFoFxNTSM on Corke's PUMA (URDF, 6 joints), the clamp active on both sides."""
    robot, ctrl, scenario, horizon, limit = "puma560-urdf", "AFoFxNTSM", "default", 0.1, 50.0
    crec, prec = tmp_path / "controller.npz", tmp_path / "plant.npz"
    opts = {"robot": robot, "scenario": scenario, "horizon": horizon, "limits": limit}
    c = nodes.start("controller", controller=ctrl, record=crec, stop_at_horizon=True, **opts)
    p = nodes.start("plant", engine="mujoco", record=prec, **opts)
    assert nodes.wait(p) == 0, nodes.output(p)
    assert nodes.wait(c) == 0, nodes.output(c)
    assert "mujoco plant of puma560-urdf" in nodes.output(p)
    arm = load_robot(robot)
    sc = load_scenario(scenario, arm, horizon)
    ref = fosmc.simulate(arm, control.get(ctrl).paper(), sc, dt=1e-4, control_dt=1e-3,
                         drive=Drive(tau_max=limit), engine="mujoco")  # fmt: skip
    assert ref.settings["engine"] == "mujoco"
    plant = np.load(prec)
    n_ticks = round(horizon / 1e-3)
    assert plant["q"].shape == (n_ticks + 1, arm.n_dof)  # every period, none lost
    np.testing.assert_allclose(plant["time"], ref.time[::10], rtol=0, atol=1e-12)
    dq = np.max(np.abs(plant["q"] - ref.q[::10]))
    assert dq <= 1e-9, dq
    assert np.max(np.abs(plant["qd"] - ref.qd[::10])) <= 1e-9
    assert np.ptp(ref.q) > 1e-2  # the arm moved: the check is not empty
    rec = fosmc.sim.load(crec)
    assert rec.q.shape == (n_ticks, arm.n_dof)
    assert np.max(np.abs(rec.tau - ref.tau[:-1:10])) <= 1e-9 * np.max(np.abs(ref.tau))
    assert np.max(np.abs(rec.tau)) == limit  # the clamp was active
    np.testing.assert_allclose(rec.adaptive[-1], ref.adaptive[-11], rtol=1e-9)
    for proc in (c, p):
        assert "Traceback" not in nodes.output(proc)
