"""A Mersenne Twister for each run of the lane engine, drawing numba's own stream.

The one-run-at-a-time loops draw the drive's noise from numba's generator
(one per thread, ``np.random.seed`` at the start of each run), which the lane
engine cannot use: it interleaves the ticks of up to 64 runs, each with its
own seed. Here every lane has its own MT19937 state, a row of ``MT`` (W, 624)
with its position in ``IDX`` (W,), seeded and stepped exactly as numba's
``numba_rnd_init``, ``numba_rnd_shuffle``, ``get_next_int32`` and
``get_next_double`` do (numba/_random.c; Matsumoto & Nishimura 1998, with
Knuth's initialisation of the reference implementation). Integer arithmetic
is exact, so a lane draws numba's uniforms to the bit
(``tests/sim/test_lane_rng.py``); the normals and the measurement noise
repeat :func:`fosmc.sim.normal.standard_normal` and
:func:`~fosmc.sim.normal.measurement_noise` (the polar method, numba's pair
order and spare) on these uniforms, compiled with the same flags, so that a
noisy run draws the same noise on either engine.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..fractional.compiled import FASTMATH

__all__ = ["lane_measurement_noise", "mt_double", "mt_seed"]

MT_N, MT_M = 624, 397
_A, _UPPER, _LOWER = np.uint64(0x9908B0DF), np.uint64(0x80000000), np.uint64(0x7FFFFFFF)
_MASK32 = np.uint64(0xFFFFFFFF)


@njit(cache=True, nogil=True)
def mt_seed(MT, IDX, ln, seed):
    """Seed lane ``ln`` as ``np.random.seed(seed)`` seeds numba's generator (seed mod 2³²)."""
    s = np.uint64(seed) & _MASK32
    for pos in range(MT_N):
        MT[ln, pos] = s
        s = (np.uint64(1812433253) * (s ^ (s >> np.uint64(30))) + np.uint64(pos + 1)) & _MASK32
    IDX[ln] = MT_N


@njit(cache=True, nogil=True)
def _twist(MT, ln):
    for i in range(MT_N):
        y = (MT[ln, i] & _UPPER) | (MT[ln, (i + 1) % MT_N] & _LOWER)
        v = MT[ln, (i + MT_M) % MT_N] ^ (y >> np.uint64(1))
        if y & np.uint64(1):
            v ^= _A
        MT[ln, i] = v


@njit(cache=True, nogil=True)
def _int32(MT, IDX, ln):
    if IDX[ln] >= MT_N:
        _twist(MT, ln)
        IDX[ln] = 0
    y = MT[ln, IDX[ln]]
    IDX[ln] += 1
    y ^= y >> np.uint64(11)
    y ^= (y << np.uint64(7)) & np.uint64(0x9D2C5680)
    y ^= (y << np.uint64(15)) & np.uint64(0xEFC60000)
    y ^= y >> np.uint64(18)
    return y & _MASK32


@njit(cache=True, nogil=True)
def mt_double(MT, IDX, ln):
    """Lane ``ln``'s next uniform draw in [0, 1), as numba's ``np.random.random()``."""
    a = float(_int32(MT, IDX, ln) >> np.uint64(5))
    b = float(_int32(MT, IDX, ln) >> np.uint64(6))
    return (a * 67108864.0 + b) / 9007199254740992.0


@njit(cache=True, fastmath=FASTMATH, nogil=True)
def _normal(MT, IDX, SPARE, ln):
    """:func:`fosmc.sim.normal.standard_normal` on lane ``ln``'s draws; its spare in SPARE."""
    if SPARE[0, ln] != 0.0:
        SPARE[0, ln] = 0.0
        return SPARE[1, ln]
    while True:  # Marsaglia's polar method, as fosmc.sim.normal.standard_normal
        x1 = 2.0 * mt_double(MT, IDX, ln) - 1.0
        x2 = 2.0 * mt_double(MT, IDX, ln) - 1.0
        r2 = x1 * x1 + x2 * x2
        if r2 < 1.0 and r2 != 0.0:
            break
    f = math.sqrt(-2.0 * math.log(r2) / r2)
    SPARE[0, ln], SPARE[1, ln] = 1.0, f * x1
    return f * x2


@njit(cache=True, fastmath=FASTMATH, nogil=True)
def lane_measurement_noise(noise, MT, IDX, SPARE, ln):
    """:func:`fosmc.sim.normal.measurement_noise` of one joint for lane ``ln``: (n_q, n_q̇).

    ``SPARE`` (2, W) holds each lane's spare state: a flag (1.0: a spare is
    kept) and the spare; a seed goes with a cleared flag.
    """
    nq, nv = 0.0, 0.0
    if noise[0] > 0:
        nq = noise[0] * _normal(MT, IDX, SPARE, ln)
    if noise[1] > 0:
        nv = noise[1] * _normal(MT, IDX, SPARE, ln)
    return nq, nv
