"""The equal-budget verdict logic on synthetic fronts, and the Verdict record."""

import numpy as np
import pytest

from fosmc.experiments.paper import verdicts as vd


def _front(rms, peak, chat):
    return np.column_stack([rms, peak, chat]).astype(float)


# A trade-off front: more torque and chattering buy a lower RMS.
BUDGET = np.geomspace(10.0, 1000.0, 7)
A = _front(1e-2 / BUDGET, BUDGET, BUDGET)


def test_dominating_front_reproduces_the_claim():
    b = A.copy()
    b[:, 0] *= 3.0  # B needs 3x the RMS at every budget
    c = vd.compare_fronts(A, b)
    assert c.outcome == "a" and c.a_wins == c.n_budgets == 14
    assert c.ratio_min == pytest.approx(3.0) and c.ratio_max == pytest.approx(3.0)
    assert vd.claim_from_outcome(c.outcome) == vd.REPRODUCED


def test_dominated_front_does_not():
    b = A.copy()
    b[:, 0] /= 2.0
    c = vd.compare_fronts(A, b)
    assert c.outcome == "b" and c.b_wins == c.n_budgets
    assert vd.claim_from_outcome(c.outcome) == vd.NOT


def test_crossing_fronts_depend_on_the_budget():
    b = A.copy()
    b[:3, 0] *= 4.0  # B worse at small budgets ...
    b[4:, 0] /= 4.0  # ... and better at large ones
    c = vd.compare_fronts(A, b)
    assert c.outcome == "depends" and c.a_wins > 0 and c.b_wins > 0
    assert c.ratio_min < 1 < c.ratio_max
    assert vd.claim_from_outcome(c.outcome) == vd.DEPENDS
    # where each wins: A at the small budgets, B at the large ones
    wins_a = [r["budget"][0] for r in c.rows if r["ratio"] > 1.1]
    wins_b = [r["budget"][0] for r in c.rows if r["ratio"] < 1 / 1.1]
    assert max(wins_a) < min(wins_b)


def test_within_the_tie_margin_is_no_advantage():
    b = A.copy()
    b[:, 0] *= 1.05
    c = vd.compare_fronts(A, b, tie=0.1)
    assert c.outcome == "tie" and c.ties == c.n_budgets
    assert vd.claim_from_outcome(c.outcome) == vd.NOT
    assert vd.compare_fronts(A, b, tie=0.01).outcome == "a"


def test_budget_slack_lets_a_slightly_larger_budget_count_as_equal():
    a = _front([1e-3], [100.0], [10.0])
    b = _front([1e-4], [108.0], [10.0])  # 8 % more torque for 10x less RMS
    assert vd.compare_fronts(a, b, tol=0.1).outcome == "b"
    # without slack, B's point is never within A's budget, but A's is within B's
    c = vd.compare_fronts(a, b, tol=0.0)
    assert c.n_budgets == 1 and c.outcome == "b"


def test_no_shared_budget():
    a = _front([1e-3], [1.0], [100.0])
    b = _front([1e-4], [100.0], [1.0])
    c = vd.compare_fronts(a, b)
    assert c.outcome == "no overlap" and c.n_budgets == 0
    assert "not decidable" in vd.claim_from_outcome(c.outcome)


def test_dominated_points_do_not_change_the_outcome():
    b = A.copy()
    b[:, 0] *= 3.0
    junk = A * np.array([10.0, 2.0, 2.0])  # A's own dominated points
    assert vd.compare_fronts(np.vstack([A, junk]), b).outcome == "a"


def test_best_within():
    p = _front([3.0, 2.0, 1.0], [1.0, 2.0, 3.0], [1.0, 1.0, 1.0])
    assert vd.best_within(p, 0, np.array([2.0, 1.0]), (1, 2), 0.0) == 2.0
    assert vd.best_within(p, 0, np.array([2.8, 1.0]), (1, 2), 0.1) == 1.0
    assert vd.best_within(p, 0, np.array([0.5, 1.0]), (1, 2), 0.1) == np.inf


def test_pairwise():
    assert vd.pairwise(1.0, 2.0) == vd.REPRODUCED
    assert vd.pairwise(2.0, 1.0) == vd.NOT
    assert vd.pairwise(1.0, 1.05, tie=0.1) == vd.NOT


def test_verdict_robustness_summary():
    v = vd.Verdict("k", "claim", "rule", "m", vd.REPRODUCED)
    assert v.robustness_summary() == "not checked"
    v.robustness = [{"setting": "control_dt 1e-4", "verdict": vd.REPRODUCED, "measured": "x"}]
    assert v.robust and v.robustness_summary() == "robust (1 settings)"
    v.robustness.append({"setting": "method gl", "verdict": vd.NOT, "measured": "1 against 2"})
    assert not v.robust
    assert v.robustness_summary() == "depends on method gl: not reproduced (1 against 2)"
    j = v.to_json()
    assert j["robust"] is False and j["verdict"] == vd.REPRODUCED and len(j["robustness"]) == 2
