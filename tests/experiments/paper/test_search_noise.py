"""The search-noise rule (issue 24): a ratio within the chosen points' movement is no verdict."""

from __future__ import annotations

import math

import pytest

from fosmc.experiments.paper import fair
from fosmc.experiments.paper.search_noise import (
    WITHIN_NOISE,
    chosen_movement,
    judge,
    movement,
    noise_margin,
    within_noise,
)


def test_the_audits_adaptation_verdict_is_within_search_noise():
    # Issue 24, point 3: AFoFxNTSM's chosen RMS 9.18e-5 -> 1.93e-5, FoFxNTSM's 2.58e-5 ->
    # 1.49e-5 after ~350 local-search runs; the 3.6 times verdict became 1.3 times.
    m = noise_margin([movement(9.18e-5, 1.93e-5), movement(2.58e-5, 1.49e-5)])
    assert m == pytest.approx(9.18 / 1.93)
    assert judge("not reproduced", 9.18e-5 / 2.58e-5, m) == WITHIN_NOISE  # 3.6 < 4.76
    assert judge("not reproduced", 1.93e-5 / 1.49e-5, m) == WITHIN_NOISE
    # a ratio beyond every movement stands
    assert judge("not reproduced", 1.05e-7 / 9.18e-5, m) == "not reproduced"


def test_movement_is_symmetric_and_at_least_one():
    assert movement(2.0, 1.0) == movement(1.0, 2.0) == 2.0
    assert movement(3.0, 3.0) == 1.0
    assert movement(math.inf, 1.0) == math.inf
    assert movement(math.inf, math.inf) == 1.0
    with pytest.raises(ValueError, match="> 0"):
        movement(0.0, 1.0)


def test_within_noise_reads_a_ratio_either_way():
    assert within_noise(1.5, 2.0) and within_noise(1 / 1.5, 2.0)
    assert not within_noise(2.5, 2.0) and not within_noise(0.4, 2.0)
    assert within_noise(2.0, 2.0)  # the margin itself is within
    assert not within_noise(math.inf, 1e9) and within_noise(math.inf, math.inf)
    assert within_noise(math.nan, 1.0)
    assert noise_margin([]) == 1.0
    with pytest.raises(ValueError, match=">= 1"):
        noise_margin([0.5])


def test_chosen_movement_between_synthetic_fronts():
    def rec(rms, peak):
        return {"metrics": {"status": "ok", "rms_steady": rms, "peak_tau_steady": peak,
                            "chattering_steady": 1.0, "peak_tau_startup": 1.0,
                            "startup_cap": 10.0}}  # fmt: skip

    n = [rec(4e-5, 40.0), rec(1e-5, 90.0)]
    n2 = [rec(1e-5, 40.0), rec(1e-6, 90.0)]

    def pick(front):
        return fair.within_budget(front, 50.0, 1.0, 0.1)

    got = chosen_movement(n, n2, pick)
    assert got == {"n": 4e-5, "2n": 1e-5, "movement": pytest.approx(4.0)}
    none = chosen_movement([rec(1e-5, 90.0)], n2, pick)
    assert none["n"] == math.inf and none["movement"] == math.inf
