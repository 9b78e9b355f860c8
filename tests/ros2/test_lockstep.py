"""End to end over real DDS (loopback, a domain per test): lock-step equals fosmc.simulate.

The plant and the controller run as two processes (``fosmc ros2 plant`` and
``fosmc ros2 controller``). In lock-step the plant publishes its state at t_k
and waits for the command that answers it, so the loop has no delay: it must
equal ``fosmc.simulate(..., delay=0)`` to 1e-9 rad (measured: 3e-17 rad).
"""

import numpy as np
import pytest

import fosmc
from fosmc import control, scenarios
from fosmc.ros2.config import load_robot, load_scenario

CASES = [
    ("puma560", "AFoFxNTSM", "paper-case-2", 0.1, None),
    # a URDF arm, another controller, the node's clamp active (slow: it compiles the UR5's
    # closed loop for the reference run; in .ci/run's slow step)
    pytest.param("ur5", "SMC", "joint-sinusoid", 0.1, 40.0, marks=pytest.mark.slow),
]


@pytest.mark.parametrize(("robot", "ctrl", "scenario", "horizon", "limit"), CASES)
def test_lockstep_over_dds_is_simulate(nodes, tmp_path, robot, ctrl, scenario, horizon, limit):
    crec, prec = tmp_path / "controller.npz", tmp_path / "plant.npz"
    opts = {"robot": robot, "scenario": scenario, "horizon": horizon, "limits": limit}
    c = nodes.start("controller", controller=ctrl, record=crec, stop_at_horizon=True, **opts)
    p = nodes.start("plant", record=prec, **opts)
    assert nodes.wait(p) == 0, nodes.output(p)
    assert nodes.wait(c) == 0, nodes.output(c)
    arm = load_robot(robot)
    sc = load_scenario(scenario, arm, horizon)
    tau_max = np.inf if limit is None else limit
    ref = fosmc.simulate(arm, control.get(ctrl).paper(), sc, dt=1e-4, control_dt=1e-3,
                         drive=fosmc.sim.Drive(tau_max=tau_max))  # fmt: skip
    plant = np.load(prec)
    n_ticks = round(horizon / 1e-3)
    assert plant["q"].shape == (n_ticks + 1, arm.n_dof)  # every period, none lost
    np.testing.assert_allclose(plant["time"], ref.time[::10], rtol=0, atol=1e-12)
    dq = np.max(np.abs(plant["q"] - ref.q[::10]))
    assert dq <= 1e-9, dq
    assert np.ptp(ref.q) > 1e-2  # the arm moved: the check is not empty
    rec = fosmc.sim.load(crec)  # the controller's record, a SimulationResult
    assert rec.q.shape == (n_ticks, arm.n_dof)
    scale = np.max(np.abs(ref.tau))
    assert np.max(np.abs(rec.tau - ref.tau[:-1:10])) <= 1e-9 * scale
    if limit is not None:
        assert np.max(np.abs(rec.tau)) == limit  # the clamp was active and told to the law
    if ref.adaptive.size:
        np.testing.assert_allclose(rec.adaptive[-1], ref.adaptive[-11], rtol=1e-9)
    for proc in (c, p):
        assert "Traceback" not in nodes.output(proc)


@pytest.mark.slow  # 13 s: two processes and matplotlib; in .ci/run's slow step
def test_the_demo_records_a_run_fosmc_plots(tmp_path, domain):
    """fosmc ros2 demo: both nodes, the record loads as a SimulationResult, and plots."""
    from fosmc.cli import main

    out, png = tmp_path / "demo.npz", tmp_path / "demo.png"
    status = main(["ros2", "demo", "--horizon", "0.05", "--out", str(out), "--plot", str(png),
                   "--domain-id", str(domain)])  # fmt: skip
    assert status == 0
    res = fosmc.sim.load(out)
    assert res.q.shape == (50, 3) and res.settings["engine"] == "ros2"
    ref = fosmc.simulate(load_robot("puma560"), control.AFoFxNTSM.paper(),
                         scenarios.paper_case(2, 0.05))  # fmt: skip
    assert np.max(np.abs(res.q - ref.q[:-1:10])) <= 1e-9
    assert png.stat().st_size > 0
