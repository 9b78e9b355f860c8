"""Fronts, convergence, choices and verdicts of the real-drive search, on synthetic records."""

import math

import numpy as np
import pytest

from fosmc.experiments.drive import fronts, noise, summary, verdicts
from fosmc.experiments.drive.trial import OBJECTIVES


def rec(i, rms, chat, sat, ok=True, violation=-1.0, estimator="difference", **extra):
    m = {"status": "ok" if ok else "diverged", "startup_violation": violation}
    for k, v in zip(
        ("rms_steady", "chattering_steady", "saturated_seconds"), (rms, chat, sat), strict=True
    ):
        m[f"{k}_worst"] = v
        m[f"{k}_mean"] = extra.get(f"{k}_mean", v)
    m["settling_worst"] = extra.get("settling", 1.0)
    m["settling_mean"] = extra.get("settling", 1.0)
    return {"trial": i, "params": {"estimator": estimator}, "metrics": m}


def test_feasible_needs_every_seed_finished_and_the_start_up_within_its_bound():
    assert fronts.feasible(rec(0, 1e-3, 1e3, 0.1))
    assert not fronts.feasible(rec(0, 1e-3, 1e3, 0.1, ok=False))
    assert not fronts.feasible(rec(0, 1e-3, 1e3, 0.1, violation=5.0))
    assert not fronts.feasible(rec(0, math.nan, 1e3, 0.1))
    assert not fronts.feasible(rec(0, 1e-3, math.inf, 0.1))


def test_the_front_keeps_exactly_the_non_dominated_feasible_records():
    rs = [
        rec(0, 1e-3, 1e3, 0.1),
        rec(1, 2e-3, 2e3, 0.2),  # 1 is dominated by 0
        rec(2, 5e-4, 5e3, 0.1),
        rec(3, 1e-4, 1e2, 0.0, violation=1.0),  # 3 infeasible
        rec(4, 1e-3, 1e3, 0.05),
    ]  # 4 dominates 0 (less saturation)
    assert [r["trial"] for r in fronts.front(rs)] == [2, 4]


def test_convergence_is_zero_when_the_second_half_finds_nothing_better():
    first = [rec(i, 10 ** -(3 + i / 4), 10 ** (3 + i / 4), 0.1) for i in range(4)]
    later = [rec(4 + i, 1e-2, 1e4, 1.0) for i in range(4)]  # all dominated
    c = fronts.convergence(first + later)
    assert c["relative"] == pytest.approx(0.0, abs=1e-12)
    assert c["epsilon"] == 0.0


def test_convergence_measures_the_decades_the_second_half_moved():
    first = [rec(0, 1e-3, 1e3, 1.0), rec(1, 1e-2, 1e4, 1.0)]
    later = [rec(2, 1e-4, 1e3, 1.0), rec(3, 1e-2, 1e4, 1.0)]  # one decade better in RMS
    c = fronts.convergence(first + later)
    assert c["epsilon"] == pytest.approx(1.0)
    assert c["relative"] > 0


def test_each_rule_picks_the_least_objective_within_its_bounds():
    ref = fronts.REFERENCE
    rs = [
        rec(0, ref["rms_steady"] * 0.5, ref["chattering_steady"] * 0.05, 0.1),
        rec(1, ref["rms_steady"] * 0.9, ref["chattering_steady"] * 0.01, 0.1),
        rec(2, ref["rms_steady"] * 2.0, ref["chattering_steady"] * 0.001, 0.1),  # RMS too big
        rec(3, ref["rms_steady"] * 0.1, ref["chattering_steady"] * 0.5, 5.0),
    ]  # saturates
    assert fronts.choose(rs, "smooth")["trial"] == 1
    assert fronts.choose(rs, "accurate")["trial"] == 0
    assert fronts.choose(rs, "target")["trial"] == 0
    assert fronts.choose(rs[3:], "target") is None
    with pytest.raises(ValueError, match="unknown rule"):
        fronts.choose(rs, "best")


def _studies(a_better: bool, chat_factor: float = 3.0):
    """Two fronts, the bad one 3 times the good one's RMS and ``chat_factor`` its chattering."""
    good = [rec(i, 10 ** (-4 - i / 10), 10 ** (3 + i / 10), 0.1, settling=0.5) for i in range(8)]
    bad = [rec(i, 3 * r["metrics"]["rms_steady_worst"],
               chat_factor * r["metrics"]["chattering_steady_worst"], 0.1, settling=2.0)
           for i, r in enumerate(good)]  # fmt: skip
    a, b = (good, bad) if a_better else (bad, good)
    return {"AFoFxNTSM": a, "ATDENTSM": b, "FoFxNTSM": b, "STA": b, "ComputedTorquePD": b}


def test_a_dominating_front_wins_every_claim_and_a_dominated_one_loses_it():
    for a_better, want in ((True, "reproduced"), (False, "not reproduced")):
        out = verdicts.judge_all(_studies(a_better))
        assert {v["key"] for v in out} == {c.key for c in verdicts.CLAIMS}
        for v in out:
            assert v["verdict"] == want, v
            assert len(v["robustness"]) == len(verdicts.SETTINGS)
        assert all(v["robust"] for v in out if a_better), out


def test_the_budget_is_the_proposed_methods_start_trial_on_this_drive():
    s = _studies(True, chat_factor=1.0)
    c = verdicts.CLAIMS[0]  # rms_case2: RMS at AFoFxNTSM's start trial's chattering, saturation
    bud = verdicts.budget_of(s, c)
    assert bud == {"chattering_steady_worst": 1e3, "saturated_seconds_worst": 0.1}
    v = verdicts.judge(s, c)
    assert v.values["best_a"] == pytest.approx(1e-4)  # only its first point is within
    assert v.values["best_b"] == pytest.approx(3e-4)
    assert v.verdict == "reproduced"


def test_the_mean_over_seeds_can_flip_a_verdict_and_the_robustness_says_so():
    s = _studies(True, chat_factor=1.0)
    for r in s["AFoFxNTSM"]:  # worse on average, better on the worst seed
        r["metrics"]["rms_steady_mean"] = 10 * r["metrics"]["rms_steady_worst"]
    v = verdicts.judge(s, verdicts.CLAIMS[0])
    assert v.verdict == "reproduced"
    assert not v.robust and "mean over seeds: not reproduced" in v.robustness_summary()


def test_the_ideal_arm_column_reads_the_shipped_fronts():
    got = verdicts.ideal_verdict(verdicts.CLAIMS[0])
    assert got in ("reproduced", "not reproduced", "depends on the budget")
    assert verdicts.ideal_verdict(verdicts.CLAIMS[-1]) is None  # no ideal front of the rival


def test_the_summary_round_trips_through_its_reader(tmp_path):
    import json

    from fosmc.experiments.drive.trial import DriveSettings

    st = DriveSettings(trials=4, population=2, seeds=1, horizon=2.0)
    studies = {
        "STA": [
            rec(0, 1e-3, 1e3, 0.1),
            rec(1, 2e-3, 5e2, 0.1),
            rec(2, 5e-3, 5e3, 1.0),
            rec(3, 1e-3, 1e3, 0.1, ok=False),
        ]
    }
    for r in studies["STA"]:
        r["params"] |= {
            "lam": 1.0,
            "k1": 1.0,
            "k2": 1.0,
            "est_cutoff": 50.0,
            "est_lipschitz": 1e3,
            "est_process": 1e4,
        }
    data = summary.summarize(
        studies, st, {"bound": 1e4, "seconds": {"STA": 1.0}, "wall_seconds": 1.0}
    )
    c = data["controllers"]["STA"]
    assert c["n_feasible"] == 3 and c["n_diverged"] == 1
    assert [p["trial"] for p in c["front"]] == [0, 1]
    assert data["objectives"] == list(OBJECTIVES)
    path = tmp_path / "drive_fronts.json"
    path.write_text(json.dumps(data))
    assert summary.load_fronts(path)["controllers"]["STA"]["front"] == c["front"]
    data["controllers"]["STA"]["front"].append(studies["STA"][3])
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"front\[2\] is not feasible"):
        summary.load_fronts(path)
    path.write_text("{")
    with pytest.raises(ValueError, match="cannot read the real-drive fronts"):
        summary.load_fronts(path)


def test_bound_share_counts_points_at_a_non_physical_end():
    pts = [
        {
            "params": {
                "lam": 0.1,
                "k1": 5.0,
                "k2": 1e6,
                "estimator": "difference",
                "est_cutoff": 500.0,
            }
        },
        {"params": {"lam": 3.0, "k1": 5.0, "k2": 1.0, "estimator": "levant", "est_lipschitz": 1.0}},
    ]
    share = summary.bound_share(pts, "STA")
    assert share["lam@lo"] == 0.5 and share["k2@hi"] == 0.5
    assert "est_cutoff@hi" not in share  # 500 Hz, Nyquist: the end of its domain
    assert share["est_lipschitz@lo"] == 1.0  # of the Levant points only
    assert np.isclose(sum(1 for k in share if k.startswith("k1")), 0)


def _data(studies):
    return {"controllers": {n: {"front": fronts.front(r)} for n, r in studies.items()}}


def test_a_ratio_within_the_search_noise_is_void_and_beyond_it_stands():
    s = _studies(True, chat_factor=1.0)  # A 3 times better in RMS at its budget
    entries = verdicts.judge_all(s)
    same = noise.with_noise(entries, [_data(s), _data(s)])  # a repeat that moved nothing
    rms = next(e for e in same if e["key"] == "rms_case2")
    assert rms["verdict"] == "reproduced" and rms["search_noise"] == 1.0
    moved = _studies(True, chat_factor=1.0)
    for r in moved["AFoFxNTSM"]:  # the repeat's AFoFxNTSM front is 5 times worse in RMS
        r["metrics"]["rms_steady_worst"] *= 5
    out = noise.with_noise(entries, [_data(s), _data(moved)])
    rms = next(e for e in out if e["key"] == "rms_case2")
    assert rms["search_noise"] == pytest.approx(5.0)
    assert rms["verdict"] == "within search noise"
    assert rms["verdict_before_noise"] == "reproduced"
    # the chattering claim's budget is an RMS: the moved RMS changes which points are within
    chat = next(e for e in out if e["key"] == "chatter_case2")
    assert chat["search_noise"] > 1.0
