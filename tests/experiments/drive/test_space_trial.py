"""The real-drive search's space, trials and scores (issue 25), without simulating."""

import math

import numpy as np
import pytest

from fosmc import control
from fosmc.experiments.drive import heldout, space, trial
from fosmc.experiments.paper import fair
from fosmc.experiments.realism import conditions as cd
from fosmc.experiments.realism.sources import PAYLOAD_KG, encoder_resolution
from fosmc.sim import SimulationDiverged, estimators
from fosmc.sim.many import RunSummary


@pytest.mark.parametrize("name", space.CONTROLLERS)
def test_the_start_trial_builds_the_start_gains_and_the_realism_estimator(name):
    ctrl, est = space.build(name, space.start_params(name))
    assert isinstance(est, estimators.FilteredDifference)
    assert est.cutoff == cd.VELOCITY_CUTOFF
    if name in fair.SPACES:
        start = fair.start_controller(name)
        got, want = ctrl.gains_dict(), start.gains_dict()
        for k, v in want.items():
            if k in ("phi", "tde_cutoff"):
                continue
            np.testing.assert_allclose(
                np.asarray(got[k], float) if not isinstance(v, str) else 0,
                np.asarray(v, float) if not isinstance(v, str) else 0,
                rtol=1e-12,
                atol=1e-3 if k in ("iota1", "iota2", "iota3", "l_hat0", "k0") else 0,
                err_msg=k,
            )
    if name in ("AFoFxNTSM", "FoFxNTSM"):
        assert ctrl.phi == 0.0  # the lower end of φ's box is the paper's sign(s)
    if name == "ATDENTSM":
        assert ctrl.tde_cutoff == math.inf and ctrl.phi == fair.ATDENTSM_START["phi"]
    if name == "STA":
        assert ctrl == control.STA.paper()


def test_every_estimator_is_built_from_its_own_parameter():
    p = space.start_params("STA") | {"est_cutoff": 120.0, "est_lipschitz": 3e3, "est_process": 7e5}
    _, d = space.build("STA", p | {"estimator": "difference"})
    _, lv = space.build("STA", p | {"estimator": "levant"})
    _, k = space.build("STA", p | {"estimator": "kalman"})
    assert d.cutoff == 120.0
    assert lv.lipschitz == 3e3
    r = encoder_resolution()
    np.testing.assert_allclose(np.broadcast_to(k.process, (3,)), 7e5)
    # R is the variance of rounding to the encoder plus the drive's noise, r²/12 + σ²
    np.testing.assert_allclose(np.asarray(k.measurement), r**2 / 12 + cd.NOISE**2, rtol=1e-12)


def test_a_cutoff_at_or_above_nyquist_is_the_raw_difference():
    p = space.start_params("STA") | {"est_cutoff": 300.0}
    _, est = space.build("STA", p, control_dt=5e-3)  # Nyquist 100 Hz
    assert est.cutoff == math.inf
    _, est = space.build("STA", p, control_dt=1e-3)  # Nyquist 500 Hz
    assert est.cutoff == 300.0


def test_the_ends_of_the_remedies_boxes_are_no_remedy():
    p = space.start_params("ATDENTSM") | {"tde_cutoff": 20.0}
    assert space.build("ATDENTSM", p)[0].tde_cutoff == 20.0
    p = space.start_params("AFoFxNTSM") | {"phi": 0.05}
    assert space.build("AFoFxNTSM", p)[0].phi == 0.05


def test_bad_trial_values_are_refused_by_name():
    p = space.start_params("STA")
    with pytest.raises(ValueError, match="missing gains for STA: k2"):
        space.build("STA", {k: v for k, v in p.items() if k != "k2"})
    with pytest.raises(ValueError, match="unknown parameters for STA: zeta"):
        space.build("STA", p | {"zeta": 1.0})
    with pytest.raises(ValueError, match="estimator must be one of"):
        space.build("STA", p | {"estimator": "magic"})
    with pytest.raises(ValueError, match="no real-drive search space for 'PID'"):
        space.space("PID")


def test_settings_refuse_bad_values():
    with pytest.raises(ValueError, match="seeds must be an integer >= 1"):
        trial.DriveSettings(seeds=0)
    with pytest.raises(ValueError, match="t_w must be below the horizon"):
        trial.DriveSettings(horizon=1.0)
    with pytest.raises(ValueError, match="unknown condition"):
        trial.DriveSettings(condition="moon")
    with pytest.raises(ValueError, match="horizon must be a finite number"):
        trial.DriveSettings(horizon=math.nan)


def test_every_controller_sees_the_same_draws_on_a_seed():
    st = trial.DriveSettings(horizon=2.0)
    seeds = trial.seeds_of(0, 3)
    a = trial.runs("STA", space.start_params("STA"), st, seeds)
    b = trial.runs("AFoFxNTSM", space.start_params("AFoFxNTSM"), st, seeds)
    for ra, rb in zip(a, b, strict=True):
        assert same_arm(ra.robot, rb.robot) and same_arm(ra.nominal, rb.nominal)
        assert ra.drive.seed == rb.drive.seed
    assert len({r.drive.seed for r in a}) == 3  # three seeds, three draws
    # the held-out seeds are none of the search's
    assert not set(trial.seeds_of(0, 16, offset=1)) & set(trial.seeds_of(0, 64))


def base_plant_with(mass):
    from fosmc import robots

    return robots.Puma560().with_payload(mass)


def same_arm(a, b):
    """Equal lumped constants: the same M(q) and G(q) at two postures, to the bit."""
    qs = (np.array([0.1, -0.4, 0.7]), np.array([1.2, 0.3, -0.5]))
    return all(
        np.array_equal(a.mass_matrix(q), b.mass_matrix(q))
        and np.array_equal(a.gravity(q), b.gravity(q))
        for q in qs
    )


def _summary(rms, chat, sat, startup=1.0, horizon=20.0):
    n = 3
    r = np.full((3, n), rms)
    c = np.full((3, n), chat)
    c[0] = startup
    return RunSummary(
        r,
        np.full((3, n), 10.0),
        c,
        np.zeros(3),
        np.full(n, 0.5),
        np.r_[np.zeros(n), sat / horizon],
        np.zeros(0),
        {"horizon": horizon},
    )


def test_a_trial_scores_the_worst_and_the_mean_seed():
    m = trial.score([_summary(1e-3, 100.0, 0.5), _summary(3e-3, 50.0, 1.5)])
    assert m["status"] == "ok" and m["n_diverged"] == 0
    assert m["rms_steady_worst"] == pytest.approx(3e-3)
    assert m["rms_steady_mean"] == pytest.approx(2e-3)
    assert m["chattering_steady_worst"] == pytest.approx(100.0)
    assert m["saturated_seconds_worst"] == pytest.approx(1.5)
    assert m["saturated_seconds_mean"] == pytest.approx(1.0)
    assert trial.objectives(m) == pytest.approx((3e-3, 100.0, 1.5))


def test_a_diverged_seed_makes_the_trial_infeasible():
    div = SimulationDiverged("nonfinite", 0.25, np.zeros(3), np.zeros(3), np.zeros(3))
    m = trial.score([_summary(1e-3, 100.0, 0.5), div])
    assert m["status"] == "diverged" and m["n_diverged"] == 1
    assert m["t_diverged_first"] == 0.25
    assert trial.objectives(m) == trial.PENALTY


def test_the_held_out_variants_change_one_thing_each():
    st = trial.DriveSettings(horizon=2.0)
    base = cd.condition(st.condition)
    assert base.payload == PAYLOAD_KG and base.disturbance == 2.0
    keys = [v.key for v in heldout.VARIANTS]
    assert keys == [
        "tuned",
        "rate_500",
        "rate_200",
        "payload_5",
        "dist_x5",
        "limits_50",
        "filter_20",
        "filter_200",
        "horizon_20",
    ]
    ctrl, est = space.build("STA", space.start_params("STA"))
    (run,) = trial.runs_of(ctrl, est, st, [7], base, payload=5.0)
    plain = trial.runs_of(ctrl, est, st, [7], base)[0]
    assert same_arm(run.robot, base_plant_with(5.0))
    assert not same_arm(plain.robot, base_plant_with(5.0))
    assert same_arm(run.nominal, plain.nominal)  # the model error is the seed's, not the payload's
