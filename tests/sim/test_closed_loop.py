"""The closed loop: the paper's cases, limits, operator and step convergence, errors."""

import numpy as np
import pytest

import fosmc
from fosmc import Bounds, Drive, control, metrics, robots, scenarios, theory

ROBOT = robots.Puma560()


@pytest.fixture(scope="module")
def case1():
    return fosmc.simulate(ROBOT, control.FoFxNTSM.paper(), scenarios.paper_case(1, 10.0),
                          dt=1e-4, control_dt=1e-3)  # fmt: skip


@pytest.fixture(scope="module")
def case2():
    return fosmc.simulate(ROBOT, control.AFoFxNTSM.paper(), scenarios.paper_case(2, 10.0),
                          dt=1e-4, control_dt=1e-3)  # fmt: skip


def test_case1_reaches_surface_before_ts1(case1):
    ts1 = theory.settling_time_bound(control.FoFxNTSM.paper()).Ts1
    reach = metrics.settling_time(case1, 1e-2, "s")
    assert np.all(reach < ts1), (reach, ts1)
    # ... and then the tracking error converges
    assert np.all(np.abs(case1.error[case1.time > 2.0]) < 1e-3)


def test_case1_lyapunov_decreases_while_reaching(case1):
    V = case1.V
    reaching = case1.time < metrics.settling_time(case1, 1e-2, "s").max()
    dv = np.diff(V[reaching][::10])  # one sample per control tick
    # Tick 0 -> 1 is the exception: D^(α-1) ε starts at 0 and grows like t^(1-α), a
    # jump of δ3 ε(0) h^0.1 / Γ(1.1) in s that no discrete control can cancel in advance.
    assert dv[0] > 0
    assert np.all(dv[1:] <= 1e-9 * V[0])


def test_case2_tracks_with_finite_rms(case2):
    rms = metrics.rms(case2)
    # measured over 10 s: 0.0128, 0.0126, 0.0504 (joint 3 starts 0.8 rad off)
    assert np.all(np.isfinite(rms)) and np.all(rms < [0.015, 0.015, 0.06])
    assert np.all(np.abs(case2.error[case2.time > 3.0]) < 2e-3)


def test_case2_estimates_never_decrease_and_freeze_in_dead_zone(case2):
    g = case2.adaptive
    dg = np.diff(g, axis=0)
    assert np.all(dg >= 0)
    # sample k holds the estimates after tick k's update, made with ‖s_k‖:
    # where ‖s_k‖ <= ω, the estimates do not move from sample k - 1 to k
    ns = np.linalg.norm(case2.s, axis=1)
    frozen = ns[1:] <= control.AFoFxNTSM.paper().omega
    assert np.all(dg[frozen] == 0)
    assert np.any(dg[~frozen] > 0)


def test_soe_and_gl_give_the_same_loop():
    sc = scenarios.paper_case(2, 2.0)
    a = fosmc.simulate(ROBOT, control.AFoFxNTSM.paper(), sc, dt=1e-4, control_dt=1e-3)
    b = fosmc.simulate(ROBOT, control.AFoFxNTSM.paper().replace(fractional_method="gl"), sc,
                       dt=1e-4, control_dt=1e-3)  # fmt: skip
    # Two schemes (L1 with SOE kernel, order 1.1; GL, order 1) at control_dt = 1e-3:
    # measured: 1.2e-2 rad apart at most in the first second, 4e-6 rad at 2 s.
    assert np.max(np.abs(a.q - b.q)) < 2e-2
    assert np.max(np.abs(a.q[-1] - b.q[-1])) < 1e-4
    ra, rb = metrics.rms(a), metrics.rms(b)
    assert np.max(np.abs(ra - rb) / rb) < 0.05


def test_alpha_to_one_recovers_integer_order():
    """α -> 1 and δ6 -> 0 reduce FoFxNTSM to the integer-order FxNTSM.

    The one remaining gap is that D^α ε -> ε̇ is a backward difference at the
    control rate in the fractional law and the measured ε̇ in FxNTSM, an O(control_dt)
    difference. Measured max |Δq| over 3 s of Case 1 at α = 0.9999: 4.6e-3 rad at
    control_dt = 1e-3, 2.2e-3 at 5e-4, 8.9e-4 at 2e-4 (first order); and at
    control_dt = 1e-3 it stops changing as α -> 1 (4.66e-3 at 0.999, 4.55e-3 at 0.99999).
    """
    sc = scenarios.paper_case(1, 3.0)
    gaps = []
    for cdt in (1e-3, 5e-4, 2e-4):
        ref = fosmc.simulate(ROBOT, control.FxNTSM.paper(), sc, dt=1e-4, control_dt=cdt)
        c = control.FoFxNTSM.paper().replace(alpha=0.9999, delta6=1e-12)
        gaps.append(np.max(np.abs(fosmc.simulate(ROBOT, c, sc, control_dt=cdt).q - ref.q)))
    slope = np.polyfit(np.log([1e-3, 5e-4, 2e-4]), np.log(gaps), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)
    assert gaps[-1] < 1e-3


def test_halving_dt_changes_rms_little():
    sc = scenarios.paper_case(2, 4.0)
    c = control.AFoFxNTSM.paper()
    r1 = metrics.rms(fosmc.simulate(ROBOT, c, sc, dt=2e-4, control_dt=1e-3))
    r2 = metrics.rms(fosmc.simulate(ROBOT, c, sc, dt=1e-4, control_dt=1e-3))
    assert np.max(np.abs(r1 - r2) / r2) < 1e-3


@pytest.mark.parametrize("guard", [1e-9, 1e-6, 1e-3])
def test_result_does_not_depend_on_the_guard(guard):
    sc = scenarios.paper_case(2, 4.0)
    ref = metrics.rms(fosmc.simulate(ROBOT, control.AFoFxNTSM.paper(), sc))
    got = metrics.rms(fosmc.simulate(ROBOT, control.AFoFxNTSM.paper().replace(guard=guard), sc))
    assert np.max(np.abs(got - ref) / ref) < 1e-3


def test_bad_steps():
    sc = scenarios.paper_case(1, 0.1)
    c = control.FoFxNTSM.paper()
    with pytest.raises(ValueError, match="dt must not exceed control_dt"):
        fosmc.simulate(ROBOT, c, sc, dt=1e-3, control_dt=1e-4)
    with pytest.raises(ValueError, match="integer multiple of dt"):
        fosmc.simulate(ROBOT, c, sc, dt=3e-4, control_dt=1e-3)
    with pytest.raises(ValueError, match=r"dt must lie in \(0, inf\)"):
        fosmc.simulate(ROBOT, c, sc, dt=0.0)


def test_divergence_raises_with_time_and_state():
    # A far too weak controller on a far too heavy disturbance leaves the q bound.
    sc = scenarios.paper_case(2, 5.0).replace(external_params=np.array([1.0, 200.0]))
    weak = control.FoFxNTSM.paper().replace(delta4=1e-3, delta5=1e-3)
    with pytest.raises(fosmc.SimulationDiverged, match=r"diverged at t = .* s .*q = "):
        fosmc.simulate(ROBOT, weak, sc, bounds=Bounds(q=0.5))


def test_result_fields_and_round_trip(tmp_path, case2):
    n = case2.time.size
    for name in ("q", "qd", "q_ref", "error", "tau", "s"):
        assert getattr(case2, name).shape == (n, 3)
    assert case2.V.shape == (n,) and case2.adaptive.shape == (n, 3)
    back = fosmc.load(case2.save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(back.q, case2.q)
    assert back.settings["controller"] == "AFoFxNTSM"


def test_saturation_and_seeded_noise():
    sc = scenarios.paper_case(2, 1.0)
    c = control.AFoFxNTSM.paper()
    sat = fosmc.simulate(ROBOT, c, sc, drive=Drive(tau_max=[80.0, 150.0, 60.0]))
    assert np.all(np.abs(sat.tau) <= [80.0, 150.0, 60.0])
    assert np.any(np.isclose(np.abs(sat.tau), [80.0, 150.0, 60.0]))  # it does bind
    a = fosmc.simulate(ROBOT, c, sc, drive=Drive(noise=(1e-4, 1e-3), seed=3))
    b = fosmc.simulate(ROBOT, c, sc, drive=Drive(noise=(1e-4, 1e-3), seed=3))
    d = fosmc.simulate(ROBOT, c, sc, drive=Drive(noise=(1e-4, 1e-3), seed=4))
    np.testing.assert_array_equal(a.q, b.q)
    assert np.max(np.abs(a.q - d.q)) > 0
    clean = fosmc.simulate(ROBOT, c, sc)
    assert np.max(np.abs(a.q - clean.q)) < 1e-2  # small noise, small effect


def test_to_pandas(case2):
    pd = pytest.importorskip("pandas")
    df = case2.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == case2.time.size
    assert {"q1", "error3", "tau2", "s1", "gain1", "V"} <= set(df.columns)
    np.testing.assert_array_equal(df["error2"].to_numpy(), case2.error[:, 1])


class _GenericPuma(robots.Puma560):
    """The AKB PUMA without its fused forward dynamics: the loop uses M⁻¹(τ - h)."""

    def kernel(self):
        return super().kernel()._replace(forward=None)


def test_fused_and_generic_forward_dynamics_give_the_same_loop():
    """The loop with the AKB kernel inlined equals the loop with the generic solve."""
    sc = scenarios.paper_case(2, 0.5)
    c = control.AFoFxNTSM.paper()
    a = fosmc.simulate(robots.Puma560(), c, sc, dt=1e-4, control_dt=1e-3)
    b = fosmc.simulate(_GenericPuma(), c, sc, dt=1e-4, control_dt=1e-3)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.tau, b.tau, rtol=1e-9, atol=1e-8)
