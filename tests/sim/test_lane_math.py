"""fosmc._lane_math.sincos: libm's sine and cosine to 2 ulp, in code LLVM vectorises."""

import re

import numpy as np
import pytest
from numba import njit

from fosmc._lane_math import sincos


@njit(error_model="numpy")
def _over(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])


def lanes(x):
    s, c = np.empty_like(x), np.empty_like(x)
    _over(x, s, c)
    return s, c


def ulps(got, want):
    return np.abs(got - want) / np.spacing(np.abs(want))


@pytest.mark.parametrize("R", [1.0, 10.0, 1e3, 1e5, 1e6])
def test_within_two_ulp_of_libm(R):
    x = np.random.default_rng(int(R)).uniform(-R, R, 200_000)
    s, c = lanes(x)
    assert ulps(s, np.sin(x)).max() <= 2.0
    assert ulps(c, np.cos(x)).max() <= 2.0
    assert np.abs(s - np.sin(x)).max() <= 2.3e-16
    assert np.abs(c - np.cos(x)).max() <= 2.3e-16


def test_the_quadrant_boundaries_and_identities():
    k = np.arange(-400, 401)
    x = np.concatenate([k * np.pi / 2, np.nextafter(k * np.pi / 2, np.inf),
                        np.nextafter(k * np.pi / 2, -np.inf), k * np.pi / 4])  # fmt: skip
    s, c = lanes(x)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=2.3e-16)
    assert np.abs(s * s + c * c - 1.0).max() <= 4.5e-16
    y = np.linspace(-3.0, 3.0, 10_001)  # odd and even
    sy, cy = lanes(y)
    sn, cn = lanes(-y)
    np.testing.assert_array_equal(sn, -sy)
    np.testing.assert_array_equal(cn, cy)


def test_no_answer_where_the_reduction_is_not_exact():
    x = np.array([np.nan, np.inf, -np.inf, 2.0**20, -(2.0**20), 1e300])
    s, c = lanes(x)
    assert np.isnan(s).all() and np.isnan(c).all()
    s, c = lanes(np.array([np.nextafter(2.0**20, 0)]))
    assert abs(s[0] - np.sin(np.nextafter(2.0**20, 0))) <= 2.3e-16


def test_a_loop_over_it_is_vectorised():
    """LLVM's packed double instructions in the loop (xmm, ymm or zmm, as the CPU has)."""
    x = np.linspace(0.0, 1.0, 64)
    lanes(x)
    asm = next(iter(_over.inspect_asm().values()))
    packed = re.findall(r"\bv?(?:mul|fmadd\d+|add|sub)pd\b", asm)
    assert len(packed) >= 10, "no packed arithmetic: the loop over sincos was not vectorised"


def test_a_fast_math_caller_compiled_first_does_not_change_it(tmp_path):
    """numba lets a callee without flags inherit its first caller's (numba#7168); not this one."""
    import os
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from numba import njit\n"
        "from fosmc.fractional.compiled import FASTMATH\n"
        "from fosmc._lane_math import sincos\n"
        "@njit(fastmath=FASTMATH)\n"
        "def fm(x):\n"
        "    return sincos(x)[0]\n"
        "@njit\n"
        "def plain(x):\n"
        "    return sincos(x)[0]\n"
        "fm(1.0)\n"
        "x = np.random.default_rng(0).uniform(-1e5, 1e5, 2000)\n"
        "print(max(abs(plain(v) - np.sin(v)) for v in x))\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # compiled afresh, not loaded
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=300)  # fmt: skip
    assert float(out.stdout) <= 2.3e-16
