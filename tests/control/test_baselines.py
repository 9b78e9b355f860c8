"""The baselines: tracking on the nominal plant, ATDENTSM's robustness, the registry."""

import math

import numpy as np
import pytest

import fosmc
from fosmc import control, metrics, robots, scenarios
from fosmc.experiments import compare, write_comparison
from tests._tiers import every_controller

ROBOT = robots.Puma560()
ALL = [
    "AFoFxNTSM", "AFoNTSM", "ATDENTSM", "ComputedTorquePD", "FoFxNTSM", "FxNTSM", "NTSM", "SMC",
    "STA",
]  # fmt: skip


def test_registry_lists_every_controller():
    assert control.available() == sorted(ALL)


@pytest.mark.parametrize("name", every_controller(ALL))
def test_every_controller_tracks_the_nominal_plant(name):
    """Case 1, 6 s: RMS below 0.2 rad per joint, and |ε| < 2e-2 rad after 3 s.
    (Measured: the worst RMS is SMC's joint 3, 0.163 rad over 6 s, from the 0.8 rad
    start; the worst error after 3 s is 1e-3 rad.)"""
    res = fosmc.simulate(ROBOT, control.get(name).paper(), scenarios.paper_case(1, 6.0))
    assert np.all(metrics.rms(res) < 0.2)
    assert np.all(np.abs(res.error[res.time > 3.0]) < 2e-2)


def _perturbed(seed: int, scale: float = 0.2) -> robots.Puma560:
    rng = np.random.default_rng(seed)
    nom = robots.Puma560()
    f = lambda v: v * (1 + scale * rng.uniform(-1, 1, np.shape(v)))  # noqa: E731
    return robots.Puma560(f(nom.inertia_constants), f(nom.motor_inertia), f(nom.gravity_terms))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_atdentsm_needs_no_model_beyond_mbar(seed):
    """On a plant whose every AKB constant is off by up to ±20 %, with its disturbance,
    ATDENTSM still tracks: |ε| < 1e-3 rad after 2 s (the law never reads the model)."""
    plant = _perturbed(seed)
    sc = scenarios.paper_case(2, 5.0)
    res = fosmc.simulate(plant, control.ATDENTSM.paper(), sc, nominal=robots.Puma560())
    assert np.all(np.abs(res.error[res.time > 2.0]) < 1e-3)
    # and its torque does not depend on the nominal model it is handed
    other = fosmc.simulate(plant, control.ATDENTSM.paper(), sc, nominal=_perturbed(seed + 10))
    np.testing.assert_array_equal(res.tau, other.tau)


@pytest.mark.parametrize(
    ("cls", "gain", "value"),
    [
        (control.ATDENTSM, "rho", 2.0), (control.ATDENTSM, "beta", 0.0),
        (control.ATDENTSM, "gamma", -1.0), (control.ComputedTorquePD, "kp", 0.0),
        (control.SMC, "lam", -1.0), (control.SMC, "phi", -0.1), (control.NTSM, "rho", 1.0),
        (control.AFoNTSM, "gamma", 1.0), (control.AFoNTSM, "alpha", 0.0),
        (control.FxNTSM, "beta1", 1.5),
    ],
)  # fmt: skip
def test_bad_gains(cls, gain, value):
    with pytest.raises(ValueError, match=rf"{gain} must lie in"):
        cls(**{gain: value})


def test_atdentsm_mbar_checked():
    with pytest.raises(ValueError, match="mbar must be finite values > 0"):
        control.ATDENTSM(mbar=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="mbar has 2 values, the robot has 3 joints"):
        fosmc.simulate(ROBOT, control.ATDENTSM(mbar=(1.0, 1.0)), scenarios.paper_case(1, 0.1))


def test_compare_end_to_end(tmp_path):
    rows, results = compare(1, horizon=1.0)  # every controller settles within 1 s
    assert [r.controller for r in rows] == sorted(ALL)
    for r in rows:
        vals = [*r.rms, r.settling_time, r.peak_torque, r.chattering, r.control_effort]
        assert r.status == "ok" and all(math.isfinite(v) for v in vals), r
    paths = write_comparison(rows, results, tmp_path, 1)
    assert all(p.stat().st_size > 0 for p in paths)
    md = (tmp_path / "compare_case1.md").read_text()
    assert md.count("\n") == len(ALL) + 2
    csv = (tmp_path / "compare_case1.csv").read_text().splitlines()
    assert len(csv) == len(ALL) + 1 and csv[0].startswith("controller,rms_q1")


def test_compare_reports_the_start_up_and_steady_windows():
    rows, results = compare(2, horizon=2.0, names=["AFoFxNTSM"])
    m = metrics.summary(results["AFoFxNTSM"])
    r = rows[0]
    assert r.rms_steady == m["rms_steady"] and r.chattering_steady == m["chattering_steady"]
    assert (r.peak_torque_startup, r.peak_torque_steady) == (m["peak_tau_startup"],
                                                              m["peak_tau_steady"])  # fmt: skip
    assert r.peak_torque == max(r.peak_torque_startup, r.peak_torque_steady)
    short, _ = compare(2, horizon=0.5, names=["AFoFxNTSM"])  # no steady window in 0.5 s
    assert math.isnan(short[0].rms_steady)


def test_comparison_files_are_named_after_what_ran(tmp_path):
    rows, results = compare(1, horizon=0.2, names=["SMC", "NTSM"])
    paths = write_comparison(rows, results, tmp_path, 1, name="ur5", title="ur5 (6 joints)")
    assert sorted(p.name for p in paths) == [
        "compare_ur5.csv", "compare_ur5.md", "compare_ur5_error.png", "compare_ur5_tau.png",
    ]  # fmt: skip
    assert write_comparison(rows, results, tmp_path / "d", 1)[0].name == ("compare_case1.csv")
