"""The lane engine's vectorised control tick: measurement, nominal model, law, actuator.

:func:`fosmc.sim._lane_template.lanes_loop` runs the control tick of a chunk's
runs through ``_ticks``, which :mod:`fosmc.sim._lane_bind` generates in one
of two ways, decided in Python when the driver is bound (:func:`tick_twins`):

- run by run (``lane_tick``, the single run's inlined ``control_tick`` with
  libm), for every law and nominal model without lane twins;
- here, for a law and a nominal model that have lane twins
  (:data:`fosmc.sim._lane_kernels.LANE_TWINS`: FoFxNTSM's and AFoFxNTSM's SOE
  laws on the AKB PUMA's nominal model), every run of the chunk at once, each
  quantity an array (rows, W) with the run innermost (:class:`TickLanes`), so
  that LLVM vectorises the nominal model (sines by
  :func:`fosmc._lane_math.sincos`), the law's powers (``lane_log``,
  ``lane_exp``), its SOE operators (:func:`fosmc.fractional.compiled.soe_lanes_step`)
  the measurement (encoder, filtered difference) and the actuator's
  saturation and delay. Only the noise is drawn run by run, each run from its
  own generator (:mod:`fosmc.sim._lane_rng`), by a run that has noise.

The loops over the lanes are compiled without fast-math
(:data:`fosmc.sim._lane_template.LANE_FASTMATH`), so a run's numbers do not
depend on the runs beside it; they agree with :func:`fosmc.simulate` to
rounding (the sines, logarithms and exponentials within 1–2 ulp of libm's,
the SOE sums in order where the single run reassociates them).

Names bound by the generated module: ``_nominal_lane`` (the nominal model's
twin) and ``_law_lanes`` (the law's).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..fractional.compiled import is_plain_soe, soe_lanes
from . import _lane_kernels
from ._lane_template import WS_S
from .actuator import saturate

_nominal_lane = _law_lanes = lane_measurement_noise = None
X_ROWS = 10  # the law twin's scratch arrays (fosmc.control._fosmc_law_lanes.ROWS of them)


class TickLanes(NamedTuple):
    """The vectorised tick's arrays of a chunk, the run (lane) last; see :func:`tick_lanes_of`."""

    G: np.ndarray  # (gains, W): each run's gains, in the fields' order
    NP: np.ndarray  # (p, W): the nominal models' parameter vectors
    QM: np.ndarray  # (n, W): the measured state
    QDM: np.ndarray
    QMP: np.ndarray  # (n, W): the last measured q, and the filtered velocity
    VF: np.ndarray
    MN: np.ndarray  # (6, W): M̂'s entries a11, a12, a13, a22, a23, a33
    HN: np.ndarray  # (n, W): ĥ
    CMD: np.ndarray  # (n, W): the law's command
    SL: np.ndarray  # (n, W): the sliding variable
    PEND: np.ndarray  # (n, W): a command waiting a period (the computation delay)
    AL: np.ndarray  # (k, W): the adaptive estimates, and the law's new ones
    ALO: np.ndarray
    X: tuple  # X_ROWS arrays (n, W), apart: the law's scratch
    TMAX: np.ndarray  # (n, W): τ_max, and 1 / ω₀ (0: no speed limit)
    INV: np.ndarray
    DELAY: np.ndarray  # (W,) int64: the computation delay in periods
    RES: np.ndarray  # (n, W): the encoders' resolutions (0: exact)
    DIFF: np.ndarray  # (W,): 1.0 if q̇ is the filtered difference of q, with filter ALPHA
    ALPHA: np.ndarray
    NOISY: np.ndarray  # (W,) int64: 1 if the run's measurement is noisy; its draws NQ, NV
    NQ: np.ndarray
    NV: np.ndarray


def tick_twins(law, mass_bias, layout, consts: tuple, n: int) -> tuple | None:
    """The lane twins of the batch's law and nominal model, or None (the tick run by run).

    Parameters
    ----------
    law, mass_bias : numba dispatchers
        The compiled law and the nominal model's ``mass_bias``.
    layout : BatchLayout
        The controller's data (:mod:`fosmc.sim._batch_bind`).
    consts : tuple of ndarray
        The law's constants, each (B, longest), and their lengths (B, m): ``(C, LC)``.
    n : int
        The number of joints.

    Returns
    -------
    tuple of str or None
        The dotted paths of the law's and the nominal model's twins.
    """
    law_twin, nominal_twin = _lane_kernels.twin_of(law), _lane_kernels.twin_of(mass_bias)
    if law_twin is None or nominal_twin is None or n != 3 or layout.gains is None:
        return None
    C, LC = consts
    if layout.const_ndims != (1, 1, 1) or layout.est_counts != (0, 0):
        return None
    for b in range(LC.shape[0]):
        if not all(is_plain_soe(C[j][b, : LC[b, j]]) for j in range(3)):
            return None
    return law_twin, nominal_twin


def tick_lanes_of(bm, bd, G, C, LC, S, LS, AD, lo: int, hi: int, on: bool) -> tuple:
    """The chunk [lo, hi)'s :class:`TickLanes` and SOE operators (run last), or stand-ins.

    Parameters
    ----------
    bm, bd, G, C, LC, S, LS, AD
        The batch's run-first arrays (:mod:`fosmc.sim.batch`).
    lo, hi : int
        The chunk.
    on : bool
        Whether the tick is vectorised; if not, arrays of one lane that are not read.

    Returns
    -------
    (TickLanes, SoeLanes)
    """
    n = bm[4].shape[1]
    if not on:
        lo, hi, G, AD = 0, 1, G[:1], AD[:1]
    W = hi - lo

    def rows(a):
        return np.ascontiguousarray(a[lo:hi].T, dtype=float)

    def z(*shape):
        return np.zeros((*shape, W))

    T = TickLanes(rows(G), rows(bm[1]), z(n), z(n), z(n), z(n), z(6), z(n), z(n), z(n), z(n),
                  rows(AD), rows(AD), tuple(z(n) for _ in range(X_ROWS)), rows(bd[0]), rows(bd[9]),
                  np.ascontiguousarray(bd[1][lo:hi], dtype=np.int64), rows(bd[6]),
                  np.asarray(bd[7][lo:hi], dtype=float), np.asarray(bd[8][lo:hi], dtype=float),
                  np.asarray((bd[4][lo:hi] > 0).any(axis=1), dtype=np.int64), z(n),
                  z(n))  # fmt: skip
    if not on:
        c = np.zeros(13)  # one SOE term, all zero
        c[1] = 1.0
        return T, soe_lanes([(c,)], [(np.zeros(n * 4),)], n)
    consts = [tuple(C[j][b, : LC[b, j]] for j in range(len(C))) for b in range(lo, hi)]
    states = [tuple(S[j][b, : LS[b, j]] for j in range(len(S))) for b in range(lo, hi)]
    return T, soe_lanes(consts, states, n)


# --- the templates (compiled in the generated lane driver) ------------------------


def draw_lanes(bd, L, T, lo):
    """The noise of every live noisy lane, run by run from its own generator, into T.NQ, T.NV.

    ``lane_tick``'s draws in its order (joint by joint, q then q̇); a lane
    without noise draws nothing, as there.
    """
    for ln in range(L.Q.shape[1]):
        if L.alive[ln] and T.NOISY[ln]:
            noise = bd[4][lo + ln]
            for i in range(L.Q.shape[0]):
                T.NQ[i, ln], T.NV[i, ln] = lane_measurement_noise(noise, L.MT, L.IDX, L.SPARE, ln)


def sense_lanes(L, T, first, period):
    """``lane_tick``'s measurement of every lane: encoder, noise, velocity, into T.QM, T.QDM."""
    for i in range(L.Q.shape[0]):
        for ln in range(L.Q.shape[1]):
            q, res = L.Q[i, ln], T.RES[i, ln]
            coded = res * np.floor(q / (res if res > 0.0 else 1.0) + 0.5)
            qm = (coded if res > 0.0 else q) + T.NQ[i, ln]
            raw = (qm - (qm if first else T.QMP[i, ln])) / period
            alpha = T.ALPHA[ln]
            vf = alpha * T.VF[i, ln] + (1.0 - alpha) * raw
            diff = T.DIFF[ln] != 0.0
            T.VF[i, ln] = vf if diff else T.VF[i, ln]
            T.QMP[i, ln] = qm
            T.QDM[i, ln] = vf if diff else L.QD[i, ln] + T.NV[i, ln]
            T.QM[i, ln] = qm


def nominal_lanes(T):
    """M̂ and ĥ of every lane's nominal model at its measured state (eq. 7), into T.MN, T.HN."""
    for ln in range(T.QM.shape[1]):
        r = _nominal_lane(T.NP, ln, T.QM[0, ln], T.QM[1, ln], T.QM[2, ln], T.QDM[0, ln],
                          T.QDM[1, ln], T.QDM[2, ln])  # fmt: skip
        T.MN[0, ln], T.MN[1, ln], T.MN[2, ln] = r[0], r[1], r[2]
        T.MN[3, ln], T.MN[4, ln], T.MN[5, ln] = r[3], r[4], r[5]
        T.HN[0, ln], T.HN[1, ln], T.HN[2, ln] = r[6], r[7], r[8]


def law_lanes(g, SO, T, L):
    """The law's twin over every lane: T.CMD, T.SL and T.AL from the measured state."""
    _law_lanes(g, SO, T.QM, T.QDM, L.QR, L.QDR, L.QDDR, T.MN, T.HN, T.AL, T.ALO, T.CMD, T.SL,
               T.X)  # fmt: skip
    for m in range(T.AL.shape[0]):
        for ln in range(T.AL.shape[1]):
            T.AL[m, ln] = T.ALO[m, ln]


def actuate_lanes(L, T):
    """``lane_tick``'s saturation and delay for every lane, into L.TAU (0 for a stopped lane)."""
    for i in range(L.Q.shape[0]):
        for ln in range(L.Q.shape[1]):
            cmd = saturate(T.CMD[i, ln], T.TMAX[i, ln], T.INV[i, ln], L.QD[i, ln])
            delayed = T.DELAY[ln] > 0  # computed at tick k, applied from tick k + 1
            tau = T.PEND[i, ln] if delayed else cmd
            T.PEND[i, ln] = cmd if delayed else T.PEND[i, ln]
            L.TAU[i, ln] = tau if L.alive[ln] else 0.0


def vec_tick(bd, AD, W, L, T, SO, g, lo, first, period):
    """One control period of every lane; the live runs' estimates and s back to AD and W."""
    draw_lanes(bd, L, T, lo)
    sense_lanes(L, T, first, period)
    nominal_lanes(T)
    law_lanes(g, SO, T, L)
    actuate_lanes(L, T)
    for ln in range(L.Q.shape[1]):
        if L.alive[ln]:
            b = lo + ln
            for m in range(AD.shape[1]):
                AD[b, m] = T.ALO[m, ln]
            for i in range(L.Q.shape[0]):
                W[WS_S][b, i] = T.SL[i, ln]
