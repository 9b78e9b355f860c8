"""Sine, cosine, logarithm and exponential that LLVM can vectorise across the runs of a batch.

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

:func:`lane_log` and :func:`lane_exp` are fdlibm's ``__ieee754_log`` and
``__ieee754_exp`` (Sun Microsystems, 1993; the algorithms of FreeBSD's and
musl's libm) with every branch turned into a select: the exponent is read and
written through the bits of the double (:func:`_bits`, :func:`_double`, one
LLVM bitcast each), the two formulas of the logarithm are both computed and
one chosen, and the special arguments are selects at the end. The lane
engine's control tick (the powers |ε|^β = exp(β log|ε|) of the paper's laws)
calls them. Accuracy, measured against NumPy (``tests/sim/test_lane_explog.py``,
10⁶ arguments per range): within 1 ulp, down to subnormal arguments of the
logarithm and results of the exponential.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["lane_exp", "lane_log", "sincos"]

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


@intrinsic
def _bits(typingctx, x):
    """The int64 whose bits are those of the float64 ``x`` (an LLVM bitcast)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _double(typingctx, i):
    """The float64 whose bits are those of the int64 ``i`` (an LLVM bitcast)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


# fdlibm's e_log.c: ln 2 in two parts (ln2_hi has 32 trailing zero bits, so k ln2_hi is
# exact), and the minimax polynomial of R(z) on [0, 0.1716] (log(1+f) = 2s + s R(s²)).
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_LG1, _LG2, _LG3 = 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01
_LG4, _LG5 = 2.222219843214978396e-01, 1.818357216161805012e-01
_LG6, _LG7 = 1.531383769920937332e-01, 1.479819860511658591e-01
_TWO54 = 2.0**54
_TINY = 2.2250738585072014e-308  # the smallest normal double
_LO32 = 0xFFFFFFFF


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")  # see the module docstring
def lane_log(x: float) -> float:
    """The natural logarithm, in arithmetic and selects only, so that a loop around it vectorises.

    Parameters
    ----------
    x : float
        The argument.

    Returns
    -------
    float
        log(x), within 1 ulp of libm's (module docstring); -inf for ±0, NaN for
        x < 0 and for NaN, +inf for +inf (fdlibm's special values).
    """
    sub = x < _TINY  # subnormal (and 0, and x < 0): scaled by 2^54 first, as fdlibm does
    xs = x * _TWO54 if sub else x
    ix = _bits(xs)
    hx = ix >> 32
    k = (hx >> 20) - 1023 - (54 if sub else 0)
    hx &= 0x000FFFFF
    i = (hx + 0x95F64) & 0x100000  # x's mantissa in [sqrt(2)/2, sqrt(2)): 1 + f
    xn = _double(((hx | (i ^ 0x3FF00000)) << 32) | (ix & _LO32))
    k += i >> 20
    f = xn - 1.0
    s = f / (2.0 + f)
    dk = float(k)
    z = s * s
    w = z * z
    t1 = w * (_LG2 + w * (_LG4 + w * _LG6))
    t2 = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7)))
    R = t2 + t1
    hfsq = 0.5 * f * f
    near = (hx - 0x6147A) | (0x6B851 - hx)  # fdlibm's choice of the two forms
    ra = dk * _LN2_HI - ((hfsq - (s * (hfsq + R) + dk * _LN2_LO)) - f)
    rb = dk * _LN2_HI - ((s * (f - R) - dk * _LN2_LO) - f)
    r = ra if near > 0 else rb
    r = r if x < np.inf else x + x  # +inf, and NaN (x < inf is false for both)
    r = r if x >= 0.0 else np.nan  # x < 0 (NaN stays NaN)
    return r if x != 0.0 else -np.inf


# fdlibm's e_exp.c: 1/ln 2, and the minimax polynomial of R(r²) on [0, 0.347]
# (exp(r) = 1 + r + r c / (2 - c)).
_INV_LN2 = 1.44269504088896338700e00
_P1, _P2 = 1.66666666666666019037e-01, -2.77777777770155933842e-03
_P3, _P4 = 6.61375632143793436117e-05, -1.65339022054652515390e-06
_P5 = 4.13813679705723846039e-08
_EXP_HI, _EXP_LO = 710.0, -746.0  # beyond: exp overflows to inf, or rounds to 0


@njit(cache=True, nogil=True, fastmath=False, error_model="numpy")  # see the module docstring
def lane_exp(x: float) -> float:
    """The exponential, in arithmetic and selects only, so that a loop around it vectorises.

    Parameters
    ----------
    x : float
        The argument.

    Returns
    -------
    float
        exp(x), within 1 ulp of libm's (module docstring), subnormal results
        included; +inf for x > 709.78 and +inf, 0 for x < -745.14 and -inf,
        NaN for NaN.
    """
    xc = x if x < _EXP_HI else _EXP_HI  # also NaN: the last select gives it back
    xc = xc if xc > _EXP_LO else _EXP_LO
    kf = np.floor(xc * _INV_LN2 + 0.5)
    hi = xc - kf * _LN2_HI  # exact: kf ln2_hi needs 43 bits
    lo = kf * _LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    k = np.int64(kf)
    k1 = k >> 1  # 2^k as 2^k1 2^k2, both normal for k in [-1076, 1025]: y 2^k1 is exact,
    k2 = k - k1  # and the second product rounds once (to a subnormal, or to inf)
    e = y * _double((k1 + 1023) << 52) * _double((k2 + 1023) << 52)
    return e if x == x else x
