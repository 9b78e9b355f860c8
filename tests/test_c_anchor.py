"""The C anchor (benchmarks/c_anchor/anchor.c) equals ``fosmc.simulate``, to rounding.

An independent check of the whole closed loop: the C is the same mathematics
written apart (the AKB PUMA with Coriolis terms derived by hand from M, the
AFoFxNTSM law, its SOE operators built from the kernel's poles and weights,
the RK4 loop), given only numbers. A run of 0.5 s of Case 2 must agree with
``fosmc.simulate``'s to the bound of ``bench_c_anchor.compare`` (|Δq| <= 1e-12
rad, |Δτ| <= 1e-10 of the peak, |Δl̂| <= 1e-12 of its scale), with the control
period equal to the plant step and ten times it. Skipped where there is no C
compiler.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_c_anchor.py"
HORIZON = 0.5
SMALL = 1e-8  # a relative change that moves q by 6e-11 to 1e-9 rad over the run


def _load():
    spec = importlib.util.spec_from_file_location("bench_c_anchor", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_c_anchor", mod)
    spec.loader.exec_module(mod)
    return mod


anchor = _load()
CC = anchor.compiler()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc, gcc, clang) on PATH")


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    folder = str(tmp_path_factory.mktemp("c_anchor"))
    return {v: anchor.build(CC, folder, v) for v in ("strict", "numba")}


@pytest.mark.parametrize("variant", ["strict", "numba"])
@pytest.mark.parametrize("control_dt", [1e-4, 1e-3])
def test_c_loop_equals_simulate(libs, variant, control_dt):
    res = anchor.run_fosmc(HORIZON, 1e-4, control_dt)
    c = anchor.run_c(libs[variant], anchor.inputs(HORIZON, 1e-4, control_dt))
    d = anchor.compare(res, c)
    assert d.within(), d
    # the run is not trivial: it tracks, switches and adapts
    assert np.max(np.abs(res.tau)) > 10.0 and np.any(res.adaptive[-1] > 0.0)


@pytest.mark.parametrize("what", ["inertia", "gain", "kernel"])
def test_the_check_sees_a_small_error(libs, what):
    """A relative change of 1e-8 in one number the C is given breaks the bound."""
    x = anchor.inputs(HORIZON, 1e-4, 1e-4)
    if what == "inertia":  # I1, of the plant only
        plant = x.plant.copy()
        plant[0] *= 1 + SMALL
        x = x._replace(plant=plant)
    elif what == "gain":  # δ3, the weight of the fractional term of s
        gains = x.gains.copy()
        gains[anchor.GAIN_NAMES.index("delta3")] *= 1 + SMALL
        x = x._replace(gains=gains)
    else:  # the SOE weights of the surface's I^(1-α), the first operator
        weights = x.weights.copy()
        weights[: x.P[0]] *= 1 + SMALL
        x = x._replace(weights=weights)
    res = anchor.run_fosmc(HORIZON, 1e-4, 1e-4)
    assert not anchor.compare(res, anchor.run_c(libs["strict"], x)).within()
