"""SOE operators of many runs at once, the run (lane) innermost, for the lane engine.

The lane engine (``fosmc.sim._lane_template``) integrates a chunk of runs
together, each quantity an array (rows, W) whose last index is the run, so
that LLVM vectorises the loops over the runs. :func:`soe_lanes` packs the SOE
operators of W runs (each run's :class:`~fosmc.fractional.StreamingOperator`
arrays, laid out as :mod:`fosmc.fractional._kernels` says) into one
:class:`SoeLanes`, and :func:`soe_lanes_step` advances one of them by one
sample in every lane, with the arithmetic of ``_soe_tick`` in its order: the
output (c0 or the start gain) x + c1 x_prev, then w_k U_k added for k = 1..P
in order, and each U_k updated from its old value.

The runs' operators may have different numbers of terms P (α and the
tolerance are gains): each is padded to the longest with terms whose
coefficients are all zero, whose U_k stays 0 and which add exact zeros at the
end of the sum, so a run's output does not depend on the runs beside it.
Runs with equal terms (the usual batch: one α) share them: the terms are
read once per group of runs, as scalars, and only the states U_k stream
through the cache (per-run terms would triple the memory read each tick).
Unlike ``_soe_tick``, compiled with reassociation (LLVM sums the w_k U_k in
vector partial sums), the sum here runs in order: the two agree to rounding.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, uint64

from ._kernels import HEADER, SOE, THREE, TWO

# Rows of SoeLanes.HD: c0, c1, the RL gain (a jump x(0) enters U_k), the start gain.
HD_C0, HD_C1, HD_RL, HD_START = 0, 1, 2, 3
LW = 64  # the lanes of a row of U: at least the lane engine's chunk (LANE_CHUNK)
UNROLL = 4  # terms a pass of the loop over the lanes (written for 4); P padded to a multiple


class SoeLanes(NamedTuple):
    """The SOE operators of a chunk of runs, the run last; see :func:`soe_lanes`.

    Attributes
    ----------
    HD : ndarray (m, 4, W)
        Per operator and run: c0, c1, the RL gain and the start gain.
    DEC, A, B, WW : ndarray (m, P, g)
        Per operator and group of runs (``SEG``): the terms' decays e^{-s_k h},
        input weights a_k and b_k, and output weights w_k.
    SEG : ndarray (g + 1,) int64
        The groups: runs ``SEG[r]`` to ``SEG[r + 1] - 1`` share their terms.
    CNT, XP : ndarray (m, 3, W)
        Per operator, channel and run: the samples seen and the last sample.
    U : ndarray (m P 3 LW,)
        The terms' states, flat: term k of channel i of operator j and lane
        ln at ((j P + k) 3 + i) LW + ln, with :data:`LW` lanes a row whatever
        the chunk's width, so that LLVM knows the distance between two terms'
        rows (a row of a (·, W) array is W apart, unknown when compiling,
        and a loop that writes one row and reads another is then not
        vectorised).
    Y, JUMP, XA, XPV : ndarray (3, W)
        Scratch of :func:`soe_lanes_step`.
    """

    HD: np.ndarray
    DEC: np.ndarray
    A: np.ndarray
    B: np.ndarray
    WW: np.ndarray
    SEG: np.ndarray
    CNT: np.ndarray
    XP: np.ndarray
    U: np.ndarray
    Y: np.ndarray
    JUMP: np.ndarray
    XA: np.ndarray
    XPV: np.ndarray


def _terms(c: np.ndarray, P: int) -> np.ndarray:
    """An SOE operator's terms (4, P): decay, a, b, w, padded with zero terms to P."""
    p = int(c[1])
    if int(c[0]) != SOE or c[7] != 0.0:
        raise ValueError("soe_lanes packs SOE operators of non-zero order only")
    t = np.zeros((4, P))
    t[:, :p] = c[HEADER : HEADER + 4 * p].reshape(4, p)
    return t


def soe_lanes(consts: list, states: list, n: int = 3) -> SoeLanes:
    """The SOE operators of W runs packed with the run innermost.

    Consecutive runs whose operators have the same terms form a group, whose
    terms are stored once and read as scalars by the loop over its runs (a
    batch over other gains than α and the tolerance is one group).

    Parameters
    ----------
    consts, states : list of tuple of ndarray
        Per run, the constants and the states of its m operators (each plain
        SOE, ``is_plain_soe``), as :class:`fosmc.law.LawOps` holds them.
    n : int, default 3
        The channels of each operator (3: the loops are written for three).

    Returns
    -------
    SoeLanes
    """
    if n != 3:
        raise ValueError(f"soe_lanes is written for 3 channels, got {n}")
    W, m = len(consts), len(consts[0])
    if W > LW:
        raise ValueError(f"soe_lanes packs at most {LW} runs, got {W}")
    P = -(-max(int(c[j][1]) for c in consts for j in range(m)) // UNROLL) * UNROLL
    terms = [np.stack([_terms(c[j], P) for j in range(m)]) for c in consts]  # (m, 4, P) each
    seg, groups = [0], [terms[0]]
    for ln in range(1, W):
        if not np.array_equal(terms[ln], groups[-1]):
            seg.append(ln)
            groups.append(terms[ln])
    seg.append(W)
    G = np.stack(groups, axis=-1)  # (m, 4, P, g)
    hd = np.zeros((m, 4, W))
    cnt, xp, u = np.zeros((m, n, W)), np.zeros((m, n, W)), np.zeros((m, P, n, LW))
    for ln in range(W):
        for j in range(m):
            c, s = consts[ln][j], states[ln][j]
            p = int(c[1])
            hd[j, :, ln] = c[2], c[3], c[4], c[8]
            st = s.reshape(n, p + 3)
            cnt[j, :, ln], xp[j, :, ln] = st[:, 0], st[:, 2]
            u[j, :p, :, ln] = st[:, 3:].T
    dec, a, b, w = (np.ascontiguousarray(G[:, r]) for r in range(4))
    z = [np.zeros((n, W)) for _ in range(4)]  # apart: LLVM checks that they do not overlap
    return SoeLanes(hd, dec, a, b, w, np.array(seg, dtype=np.int64), cnt, xp, u.ravel(), *z)


@njit(cache=True, inline="always")
def soe_lanes_step(S, j, X, OUT):
    """Advance operator ``j`` of ``S`` by one sample ``X`` (3, W) in every lane; into OUT.

    Inlined at numba-IR level into a loop function compiled without fast-math
    (the lane engine's), so that every lane rounds alike in the vector body and
    the remainder.

    Parameters
    ----------
    S : SoeLanes
        The operators, advanced in place.
    j : int
        The operator.
    X : ndarray (3, W)
        One sample per channel and lane.
    OUT : ndarray (3, W)
        Receives the operator's value per channel and lane.
    """
    W, P = X.shape[1], S.DEC.shape[1]
    Y, JUMP, XA, XPV, U = S.Y, S.JUMP, S.XA, S.XPV, S.U
    for i in range(3):
        for ln in range(W):
            x = X[i, ln]
            first = S.CNT[j, i, ln] == 0.0
            xp = S.XP[j, i, ln]
            c = S.HD[j, HD_START, ln] if first else S.HD[j, HD_C0, ln]
            Y[i, ln] = c * x + S.HD[j, HD_C1, ln] * xp
            JUMP[i, ln] = x if (first and S.HD[j, HD_RL, ln] != 0.0) else 0.0
            XA[i, ln] = 0.0 if first else x
            XPV[i, ln] = xp
    row = uint64(3 * LW)  # from one term's row of U to the next
    for r in range(S.SEG.shape[0] - 1):  # a group of lanes that share their terms
        lo, hi = uint64(S.SEG[r]), uint64(S.SEG[r + 1])  # unsigned: no negative-index test
        for i in range(3):
            for k in range(0, P, UNROLL):  # four terms a pass: Y, the inputs read once
                o = (uint64(j * P + k) * uint64(3) + uint64(i)) * uint64(LW)
                d0, a0, b0, w0 = S.DEC[j, k, r], S.A[j, k, r], S.B[j, k, r], S.WW[j, k, r]
                d1, a1, b1, w1 = (S.DEC[j, k + 1, r], S.A[j, k + 1, r], S.B[j, k + 1, r],
                                  S.WW[j, k + 1, r])  # fmt: skip
                d2, a2, b2, w2 = (S.DEC[j, k + 2, r], S.A[j, k + 2, r], S.B[j, k + 2, r],
                                  S.WW[j, k + 2, r])  # fmt: skip
                d3, a3, b3, w3 = (S.DEC[j, k + 3, r], S.A[j, k + 3, r], S.B[j, k + 3, r],
                                  S.WW[j, k + 3, r])  # fmt: skip
                for ln in range(lo, hi):
                    jump, xa, xp, y = JUMP[i, ln], XA[i, ln], XPV[i, ln], Y[i, ln]
                    q = o + ln
                    u = U[q]
                    y += w0 * u
                    U[q] = d0 * (u + jump) + a0 * xa + b0 * xp
                    u = U[q + row]
                    y += w1 * u
                    U[q + row] = d1 * (u + jump) + a1 * xa + b1 * xp
                    u = U[q + TWO * row]
                    y += w2 * u
                    U[q + TWO * row] = d2 * (u + jump) + a2 * xa + b2 * xp
                    u = U[q + THREE * row]
                    y += w3 * u
                    U[q + THREE * row] = d3 * (u + jump) + a3 * xa + b3 * xp
                    Y[i, ln] = y
    for i in range(3):
        for ln in range(W):
            S.XP[j, i, ln] = X[i, ln]
            S.CNT[j, i, ln] += 1.0
            OUT[i, ln] = Y[i, ln]
