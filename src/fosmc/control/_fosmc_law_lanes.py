r"""The lane twins of FoFxNTSM's and AFoFxNTSM's SOE laws, eqs. (9), (19)–(21), (32)–(34).

:func:`fosmc_lanes` and :func:`afosmc_lanes` compute one tick of
:func:`fosmc.control._fosmc_law.fosmc_law_soe` and ``afosmc_law_soe`` for W
runs at once, each quantity an array (rows, W) with the run (the lane)
innermost, so that LLVM vectorises every loop over the lanes (the lane
engine's control tick, ``fosmc.sim._lane_tick``). Each run has its own gains
(``g``: the gains NamedTuple with a (W,) array per field), its own SOE
operators (:class:`fosmc.fractional.compiled.SoeLanes`, any α and so any
number of terms) and its own estimates l̂ (``AL`` (3, W)).

The arithmetic is ``_law``'s, in its order, with the powers
|x|^p = exp(p log|x|) of :func:`fosmc._lane_math.lane_log` and ``lane_exp``
(within 1 ulp of libm's), the branches as selects (ε = 0, the guard of K(ε),
s = 0, the boundary layer φ, the dead zone of eq. 34 and δ6 = 0), and no
fast-math: a run agrees with the single run's law to rounding, and its
numbers do not depend on the lanes beside it. The inputs are those of the
scalar law with the nominal model as entries: ``MN`` (6, W) the entries a11,
a12, a13, a22, a23, a33 of the symmetric M̂, ``HN`` (3, W) ĥ; the estimates
are read from ``AL`` and written to ``ALO`` (k, W). The scratch ``X`` is a
tuple of at least :data:`ROWS` arrays (3, W), each allocated apart: a loop
that writes one row of an array and reads another of the same array is not
vectorised (LLVM cannot prove their distance, a multiple of W, safe), while
apart, their overlap is checked once per loop.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._lane_math import lane_exp, lane_log
from ..fractional.compiled import soe_lanes_step

# The arrays of the scratch X: ε, ε̇, D^(α-1) ε, D^α ε, the bracket {…}, sign(s), sat(s/φ),
# D^α1 sat(s/φ), and the norms (rows ‖q‖, ‖q̇‖², ‖s‖).
_E, _ED, _FI, _FD, _FS, _SGN, _SW, _F2, _NRM = 0, 1, 2, 3, 4, 5, 6, 7, 8
ROWS = 9


@njit(cache=True, inline="always")
def fosmc_lanes(g, soe, QM, QDM, QR, QDR, QDDR, MN, HN, AL, ALO, CMD, SL, X):
    """FoFxNTSM (known bounds ι), eqs. (19)–(21): one tick of every lane (module docstring)."""
    _law_lanes(g, soe, QM, QDM, QR, QDR, QDDR, MN, HN, AL, ALO, CMD, SL, X, False)


@njit(cache=True, inline="always")
def afosmc_lanes(g, soe, QM, QDM, QR, QDR, QDDR, MN, HN, AL, ALO, CMD, SL, X):
    """AFoFxNTSM (the estimates l̂ of eq. 34), eqs. (32)–(34): one tick of every lane."""
    _law_lanes(g, soe, QM, QDM, QR, QDR, QDDR, MN, HN, AL, ALO, CMD, SL, X, True)


@njit(cache=True, inline="always")
def _powers(ae, ed, fi, fd, b1, b2, d1, d2, d3, kg, guard, e):
    """s_i (eq. 9) and the bracket's first terms, δ1 K(ε) ε̇ + β2 δ2 |ε|^(β2-1) ε̇ + δ3 D^α ε."""
    pos = ae != 0.0
    le = lane_log(ae if pos else 1.0)
    p1 = lane_exp(b1 * le)  # |ε|^β1
    p2 = lane_exp(b2 * le)  # |ε|^β2
    k2 = b2 * p2 / ae  # β2 |ε|^(β2-1)
    k1 = b1 * (p1 / ae if ae >= guard else kg)  # K(ε), guarded
    p1 = p1 if pos else 0.0
    p2 = p2 if pos else 0.0
    k1 = k1 if pos else 0.0
    k2 = k2 if pos else 0.0
    sg = 1.0 if e > 0 else -1.0
    s = ed + sg * (d1 * p1 + d2 * p2) + d3 * fi  # (9)
    return s, (d1 * k1 + d2 * k2) * ed + d3 * fd


@njit(cache=True, inline="always")
def _law_lanes(g, soe, QM, QDM, QR, QDR, QDDR, MN, HN, AL, ALO, CMD, SL, X, adaptive):
    """The body of both; ``adaptive`` is a constant of the caller."""
    n, W = QM.shape[0], QM.shape[1]
    E, ED, FI, FD, FS, SGN, SW, F2, NRM = (
        X[_E],
        X[_ED],
        X[_FI],
        X[_FD],
        X[_FS],
        X[_SGN],
        X[_SW],
        X[_F2],
        X[_NRM],
    )
    for i in range(n):
        for ln in range(W):
            E[i, ln] = QM[i, ln] - QR[i, ln]
            ED[i, ln] = QDM[i, ln] - QDR[i, ln]
    soe_lanes_step(soe, 0, E, FI)  # D^(α-1) ε
    soe_lanes_step(soe, 1, E, FD)  # D^α ε
    for ln in range(W):
        d1, d2, d3 = g.delta1[ln], g.delta2[ln], g.delta3[ln]
        b1, b2, guard, phi = g.beta1[ln], g.beta2[ln], g.guard[ln], g.phi[ln]
        kg = lane_exp((b1 - 1.0) * lane_log(guard))  # guard^(β1-1)
        nq = 0.0
        nqd2 = 0.0
        ns = 0.0
        for i in range(3):
            nq += QM[i, ln] * QM[i, ln]
            nqd2 += QDM[i, ln] * QDM[i, ln]
        for i in range(3):
            e = E[i, ln]
            s, fs = _powers(abs(e), ED[i, ln], FI[i, ln], FD[i, ln], b1, b2, d1, d2, d3, kg,
                            guard, e)  # fmt: skip
            SL[i, ln] = s
            ns += s * s
            FS[i, ln] = fs
            sg = 1.0 if s > 0 else (-1.0 if s < 0 else 0.0)
            SGN[i, ln] = sg
            y = s / (phi if phi > 0.0 else 1.0)  # sat(s/φ), or sign(s) for φ = 0
            sat = 1.0 if y > 1.0 else (-1.0 if y < -1.0 else y)
            SW[i, ln] = sat if phi > 0.0 else sg
        NRM[0, ln] = np.sqrt(nq)
        NRM[1, ln] = nqd2
        NRM[2, ln] = np.sqrt(ns)
    soe_lanes_step(soe, 2, SW, F2)  # D^α1 sat(s/φ)
    for ln in range(W):
        d4, d5, d6 = g.delta4[ln], g.delta5[ln], g.delta6[ln]
        z1, z2, phi = g.zeta1[ln], g.zeta2[ln], g.phi[ln]
        nq, nqd2, ns = NRM[0, ln], NRM[1, ln], NRM[2, ln]
        if adaptive:  # (32)-(33): the estimates l̂ in place of ι
            l1, l2, l3 = AL[0, ln], AL[1, ln], AL[2, ln]
        else:
            l1, l2, l3 = g.iota1[ln], g.iota2[ln], g.iota3[ln]
        bound = l1 + l2 * nq + l3 * nqd2
        u0 = _bracket(SGN[0, ln], SW[0, ln], FS[0, ln], F2[0, ln], SL[0, ln], QDDR[0, ln], bound,
                      d4, d5, d6, z1, z2, phi)  # fmt: skip
        u1 = _bracket(SGN[1, ln], SW[1, ln], FS[1, ln], F2[1, ln], SL[1, ln], QDDR[1, ln], bound,
                      d4, d5, d6, z1, z2, phi)  # fmt: skip
        u2 = _bracket(SGN[2, ln], SW[2, ln], FS[2, ln], F2[2, ln], SL[2, ln], QDDR[2, ln], bound,
                      d4, d5, d6, z1, z2, phi)  # fmt: skip
        a11, a12, a13, a22, a23, a33 = (
            MN[0, ln],
            MN[1, ln],
            MN[2, ln],
            MN[3, ln],
            MN[4, ln],
            MN[5, ln],
        )
        CMD[0, ln] = HN[0, ln] + a11 * u0 + a12 * u1 + a13 * u2  # τ = ĥ + M̂ (q̈_d - {…})
        CMD[1, ln] = HN[1, ln] + a12 * u0 + a22 * u1 + a23 * u2
        CMD[2, ln] = HN[2, ln] + a13 * u0 + a23 * u1 + a33 * u2
        if adaptive:  # (34), dead zone ‖s‖ <= ω, forward Euler at the control period
            dt, on = g.control_dt[ln], ns > g.omega[ln]
            ALO[0, ln] = AL[0, ln] + dt * g.gamma1[ln] * ns if on else AL[0, ln]
            ALO[1, ln] = AL[1, ln] + dt * g.gamma2[ln] * ns * nq if on else AL[1, ln]
            ALO[2, ln] = AL[2, ln] + dt * g.gamma3[ln] * ns * nqd2 if on else AL[2, ln]


@njit(cache=True, inline="always")
def _bracket(sg, sw, fs, f2, s, qddr, bound, d4, d5, d6, z1, z2, phi):
    """q̈_d - {…} of a joint (eqs. 19–21, 33): the bracket completed with the switching terms."""
    a_s = abs(s)
    pos = a_s > 0.0
    ls = lane_log(a_s if pos else 1.0)
    reach = d4 * lane_exp(z1 * ls) + d5 * lane_exp(z2 * ls)
    reach = reach if pos else 0.0
    f2 = f2 if d6 != 0.0 else 0.0  # not advanced for δ6 = 0: zeros
    layer = fs + (bound * sw + reach * sg + d6 * f2)
    plain = fs + ((bound + reach) * sg + d6 * f2)  # φ = 0: the expression as it was
    return qddr - (layer if phi > 0.0 else plain)
