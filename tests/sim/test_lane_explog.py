"""fosmc._lane_math.lane_log and lane_exp: NumPy's logarithm and exponential to 1 ulp, in
code LLVM vectorises (fdlibm's algorithms with selects for branches)."""

import re

import numpy as np
import pytest
from numba import njit

from fosmc._lane_math import lane_exp, lane_log

N = 1_000_000


@njit(error_model="numpy")
def _log(x, out):
    for i in range(x.shape[0]):
        out[i] = lane_log(x[i])


@njit(error_model="numpy")
def _exp(x, out):
    for i in range(x.shape[0]):
        out[i] = lane_exp(x[i])


def apply(f, x):
    out = np.empty_like(x)
    f(x, out)
    return out


def ulps(got, want):
    """|got - want| in units of the last place of want (subnormals: of the smallest)."""
    return np.abs(got - want) / np.spacing(np.abs(want))


LOG_RANGES = {  # log10 of the arguments: |ε| and |s| of the laws, tiny to huge
    "subnormal": (-323.0, -307.7),
    "tiny": (-300.0, -30.0),
    "small": (-30.0, 0.0),
    "near 1": (-0.2, 0.2),
    "large": (0.0, 300.0),
}


@pytest.mark.parametrize("name", LOG_RANGES)
def test_log_within_one_ulp_of_numpy(name):
    lo, hi = LOG_RANGES[name]
    x = 10.0 ** np.random.default_rng(len(name)).uniform(lo, hi, N)
    x = x[x > 0]
    assert ulps(apply(_log, x), np.log(x)).max() <= 1.0


EXP_RANGES = {  # the laws' β log|ε| and ζ log|s|: to underflow and overflow
    "subnormal results": (-745.1, -708.4),
    "negative": (-708.0, -1.0),
    "small": (-1.0, 1.0),
    "positive": (1.0, 700.0),
    "to overflow": (700.0, 709.78),
}


@pytest.mark.parametrize("name", EXP_RANGES)
def test_exp_within_one_ulp_of_numpy(name):
    lo, hi = EXP_RANGES[name]
    x = np.random.default_rng(len(name)).uniform(lo, hi, N)
    assert ulps(apply(_exp, x), np.exp(x)).max() <= 1.0


def test_special_values():
    x = np.array([0.0, -0.0, -1.0, -np.inf, np.inf, np.nan, 1.0, 5e-324, 1e-300, 1.7e308])
    with np.errstate(divide="ignore", invalid="ignore"):
        np.testing.assert_array_equal(apply(_log, x), np.log(x))  # -inf, NaN, inf, 0 as libm
    y = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 709.79, 710.0, 1e300, -745.2, -1e300,
                  1e-300, -1e-300])  # fmt: skip
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(apply(_exp, y), np.exp(y))
    assert apply(_exp, np.array([-745.13]))[0] == 5e-324  # the smallest subnormal
    assert apply(_log, np.array([1.0]))[0] == 0.0 and apply(_exp, np.array([0.0]))[0] == 1.0


def test_a_loop_over_them_is_vectorised():
    """LLVM's packed double instructions in the loops (xmm, ymm or zmm, as the CPU has)."""
    x = np.linspace(0.5, 2.0, 64)
    for f in (_log, _exp):
        apply(f, x)
        asm = next(iter(f.inspect_asm().values()))
        packed = re.findall(r"\bv?(?:mul|fmadd\d+|add|sub|div)pd\b", asm)
        assert len(packed) >= 10, f"{f.__name__}: no packed arithmetic, not vectorised"
