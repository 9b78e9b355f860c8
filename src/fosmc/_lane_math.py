"""Sine and cosine that LLVM can vectorise across the runs of a batch.

A call of libm's ``sin`` or ``cos`` inside a loop stops LLVM from vectorising
the loop: numba has no vector math library to map it to. Intel's SVML would
be one, but PyPI's llvmlite is not built to use it (``numba -s`` reports
"SVML Operational: False" even with ``icc_rt`` installed; see
``docs/speed.md``). :func:`sincos` is therefore written in arithmetic only: a
Cody-Waite reduction by π/2 in three parts, then Taylor polynomials on
[-π/4, π/4] and a choice of quadrant by selects, with no branch and no call.
Inlined into a loop over the runs of a batch (the lane engine,
:mod:`fosmc.sim._lane_template`), it compiles to packed AVX-512 or AVX2
instructions.

Accuracy, measured against libm (``tests/sim/test_lane_math.py``, 10⁶
arguments per range up to |x| = 10⁶): within 2 units in the last place of
the result, and within 2.3e-16 absolute. For |x| >= 2²⁰ (about 1.05e6) it
returns NaN, as for a non-finite x: there the reduction's k·π/2 is no longer
exact, and an angle that large in the simulator (a joint angle, or a
velocity under ``sin`` in a disturbance) belongs to a run that has diverged,
which its loop then reports as non-finite. It is compiled without fast-math
flags, so that LLVM cannot reassociate the three-part reduction; LLVM's
inliner keeps those flags when it inlines it into a fast-math caller. The
flags are set explicitly (``fastmath=False``): numba lets a callee that sets
none inherit its first caller's, and its disk cache does not tell them apart
(numba#7168), so a reduction once compiled under a caller's reassociation
(measured: 3.9e-12 absolute at |x| <= 10⁵, 7e4 ulp at |x| <= 10) would be
served to every later caller.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["sincos"]

# π/2 in three 33-bit parts (fdlibm's __ieee754_rem_pio2 constants, as published): k·P1 and
# k·P2 are exact for |k| < 2²⁰, so the remainder r = x - k π/2 is exact to ~k·8.5e-32.
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01
_HUGE = 2.0**20  # |x| from here gives NaN: past 2²⁰ π/2, k·P1 is no longer exact

# Taylor coefficients (-1)^j / (2j+1)! for r³..r¹⁷, and (-1)^j / (2j)! for r⁴..r¹⁶. On
# |r| <= π/4, the first omitted terms are below 1e-19 (sine) and 4e-21 (cosine).
_S = tuple((-1.0) ** j / math.factorial(2 * j + 1) for j in range(1, 9))
_C = tuple((-1.0) ** j / math.factorial(2 * j) for j in range(2, 9))
S1, S2, S3, S4, S5, S6, S7, S8 = _S
C2, C3, C4, C5, C6, C7, C8 = _C


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")  # both explicit: see above
def sincos(x: float) -> tuple[float, float]:
    """sin(x) and cos(x), in arithmetic only, so that a loop around it vectorises.

    Parameters
    ----------
    x : float
        The angle, rad. A non-finite ``x`` gives NaN for both.

    Returns
    -------
    s : float
        sin(x), within 2 ulp of libm's for |x| <= 1e5 (module docstring).
    c : float
        cos(x), likewise.
    """
    x = x if abs(x) < _HUGE else np.nan  # beyond, k π/2 is not exact: no answer, not a wrong one
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = x - k * _PIO2_1
    r = r - k * _PIO2_2
    r = r - k * _PIO2_3
    z = r * r
    s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * (S6 + z * (S7 + z * S8)))))))
    c = 1.0 - 0.5 * z + z * z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * (C6 + z * (C7 + z * C8))))))
    q = np.int64(k) & 3
    sv = c if (q & 1) else s
    cv = s if (q & 1) else c
    if q & 2:
        sv = -sv
    if (q + 1) & 2:
        cv = -cv
    return sv, cv
