"""Each condition of the realism study does what it says, tested on its own."""

import numpy as np
import pytest

import fosmc
from fosmc import control, metrics
from fosmc.experiments.realism import conditions as cd
from fosmc.experiments.realism.sources import (
    ENCODER_COUNTS,
    GEAR_RATIOS,
    TORQUE_LIMITS,
    encoder_resolution,
)
from fosmc.experiments.realism.startup import blended_scenario
from fosmc.robots import Puma560
from tests._tiers import every_controller

CTRL = control.AFoFxNTSM.paper()


def run(key, horizon=1.5, seed=3, ctrl=CTRL, case=2):
    st = cd.setup(cd.condition(key), case, horizon, 1e-4, seed)
    return st, fosmc.simulate(st.plant, ctrl, st.scenario, nominal=st.nominal, **st.kwargs)


def test_the_table_has_every_item_of_the_issue():
    conds = cd.CONDITIONS
    assert {c.family for c in conds} == set(range(10))
    assert len({c.key for c in conds}) == len(conds)
    fr = {c.tau_fraction for c in conds if c.family == 1}
    assert fr == {1.0, cd.REDUCED} and cd.REDUCED < 1
    assert {c.control_dt for c in conds} >= {1e-3, 2e-3, 5e-3}
    assert {c.disturbance for c in conds if c.family == 7} == {2.0, 5.0}
    assert any(c.model_error == 0.2 for c in conds) and any(c.payload > 0 for c in conds)
    assert any(c.encoder and not c.noise for c in conds)
    assert any(c.encoder and c.noise for c in conds) and any(c.delay == 1 for c in conds)
    for key in ("realistic", "realistic_blended"):  # every family at its nominal level
        c = cd.condition(key)
        assert c.tau_fraction == 1.0 and c.encoder and c.noise and c.delay == 1
        assert c.model_error and c.payload and c.disturbance == 2.0 and c.random
    assert cd.condition("realistic_blended").blended
    with pytest.raises(ValueError, match="unknown condition"):
        cd.condition("nope")


def test_encoder_resolution_matches_the_controller_conversion_factors():
    res = encoder_resolution()
    np.testing.assert_allclose(res, 2 * np.pi / (ENCODER_COUNTS * GEAR_RATIOS))
    # counts per joint degree of the PUMA controller (the cited source)
    np.testing.assert_allclose(1 / np.degrees(res), [173.92, 239.59, 149.18], atol=0.01)
    assert TORQUE_LIMITS.tolist() == [97.6, 186.4, 89.4]


def test_saturation_binds_at_the_limits():
    st, res = run("torque_50")
    lim = cd.REDUCED * TORQUE_LIMITS
    np.testing.assert_allclose(np.abs(res.tau).max(axis=0), lim)  # reached, never exceeded
    free = fosmc.simulate(st.plant, CTRL, st.scenario)
    assert np.all(np.abs(free.tau).max(axis=0) > lim)  # without limits the start-up exceeds them


def test_the_nominal_model_really_differs_from_the_plant():
    st = cd.setup(cd.condition("model_20"), 2, 1.0, 1e-4, 5)
    truth = Puma560()
    np.testing.assert_array_equal(st.plant.constants, truth.constants)
    ratio = np.concatenate([st.nominal.constants / truth.constants,
                            st.nominal.gravity_terms / truth.gravity_terms])  # fmt: skip
    assert np.all(np.abs(ratio - 1) <= 0.2) and np.max(np.abs(ratio - 1)) > 0.1
    q = np.array([0.1, -0.4, 0.7])
    assert np.abs(st.nominal.mass_matrix(q) - truth.mass_matrix(q)).max() > 1e-2
    other = cd.setup(cd.condition("model_20"), 2, 1.0, 1e-4, 6)
    assert not np.array_equal(other.nominal.constants, st.nominal.constants)
    again = cd.setup(cd.condition("model_20"), 2, 1.0, 1e-4, 5)
    np.testing.assert_array_equal(again.nominal.constants, st.nominal.constants)


def test_the_payload_is_in_the_plant_only():
    st = cd.setup(cd.condition("payload"), 2, 1.0, 1e-4, 5)
    assert 0 < st.payload <= 2.5
    np.testing.assert_array_equal(st.nominal.constants, Puma560().constants)
    np.testing.assert_allclose(st.plant.constants, Puma560().with_payload(st.payload).constants)


@pytest.mark.parametrize("key, period", [("rate_500", 2e-3), ("rate_200", 5e-3)])
def test_a_rate_change_changes_control_dt(key, period):
    st, res = run(key, horizon=0.5)
    assert st.kwargs["control_dt"] == period and res.settings["control_dt"] == period
    # the torque is held over each control period: it changes only at its ticks
    change = np.nonzero(np.any(np.diff(res.tau, axis=0) != 0, axis=1))[0] + 1
    assert np.allclose(np.round(res.time[change] / period) * period, res.time[change])
    assert np.min(np.diff(res.time[change])) == pytest.approx(period)


def test_disturbance_scales_both_cases():
    for case in (1, 2):
        st = cd.setup(cd.condition("dist_x5"), case, 1.0, 1e-4, 0)
        assert st.scenario.external_params.tolist() == [5.0, 5.0]
    assert cd.setup(cd.condition("ideal"), 1, 1.0, 1e-4, 0).scenario.external_params.tolist() \
        == [0.0, 0.0]  # fmt: skip


@pytest.mark.parametrize("name", every_controller(["AFoFxNTSM", "ATDENTSM"]))
def test_the_blended_start_removes_the_t0_spike(name):
    ctrl = control.get(name).paper()
    _, plain = run("ideal", horizon=1.5, ctrl=ctrl)
    st, blended = run("blended", horizon=1.5, ctrl=ctrl)
    p0, p1 = (metrics.peak_torque(r, "startup").max() for r in (plain, blended))
    tau0 = np.abs(blended.tau[0]).max()
    # no impulse: the first torque is what holding the arm against gravity and τ_f + τ_d takes
    assert tau0 < 60 and p1 < 80 and (name == "ATDENTSM" or p0 > 10 * p1)
    np.testing.assert_allclose(blended.error[0], 0.0, atol=1e-12)  # starts at the measured q
    q_d = st.reference.reference_at(blended.time)[0]
    late = blended.time >= 0.5
    np.testing.assert_allclose(blended.q_ref[late], q_d[late], atol=1e-12)  # q_d after T_b


def test_blended_scenario_checks_its_input():
    sc = fosmc.scenarios.paper_case(2, 1.0)
    with pytest.raises(ValueError, match="blend_time"):
        blended_scenario(sc, blend_time=0.0)
    with pytest.raises(ValueError, match="q_measured"):
        blended_scenario(sc, q_measured=[0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="sinusoid_reference"):
        blended_scenario(blended_scenario(sc))


def test_encoder_condition_quantizes_what_the_controller_sees():
    st, res = run("encoder", horizon=0.5)
    sensor = st.kwargs["drive"].sensor
    np.testing.assert_allclose(sensor.resolutions(3), encoder_resolution())
    assert sensor.velocity == "difference" and sensor.cutoff == cd.VELOCITY_CUTOFF
    _, ideal = run("ideal", horizon=0.5)
    assert not np.allclose(res.tau, ideal.tau)  # the measurement changed the control


def test_the_filter_conditions_change_only_the_cutoff():
    base = cd.condition("encoder")
    for key, fc in (("encoder_f20", 20.0), ("encoder_f200", 200.0)):
        c = cd.condition(key)
        assert c.cutoff == fc != base.cutoff
        st = cd.setup(c, 2, 0.5, 1e-4, 0)
        assert st.kwargs["drive"].sensor.cutoff == fc
        assert {k: v for k, v in vars(c).items() if k not in ("key", "label", "cutoff")} == {
            k: v for k, v in vars(base).items() if k not in ("key", "label", "cutoff")
        }
