"""Standard normal draws for the drive's noise, the same whatever a process compiled first.

Numba's ``np.random.standard_normal`` computes its pair of draws in an internal
subroutine (``numba.cpython.randomimpl._gauss_pair_impl``) that numba compiles
once per process, with the fast-math flags of the first function to ask for
it, and then links into every later caller. Its sum ``x1*x1 + x2*x2`` is
fused into one FMA or not depending on those flags, so a closed loop's noise,
and with it every later bit of a noisy run, depended on which function of the
process drew a normal first (numba/numba#7168 describes the same order effect
for the flags of called functions). The loop cache then handed such a loop to
other processes: in one CI run, the realism study's loops were compiled in a
test worker that had drawn from an unflagged function first, and the realism
page moved in its third digit (a median peak torque of 164 N m became 167).

fosmc draws its normals here, compiled with flags of its own
(:data:`fosmc.fractional.compiled.FASTMATH`, those of the loop, so that the
draws are those a loop compiled first in its process made before): the polar
method, the pair's order and the spare kept for the next call as numba has them,
from numba's uniform draws (``np.random.random``, whose arithmetic is exact,
so that no flag can change it). The spare is the caller's explicit state,
``(has_spare, spare)``, and a fresh ``np.random.seed`` goes with a fresh
``(False, 0.0)``, as numba's seed clears its own spare.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..fractional.compiled import FASTMATH

__all__ = ["NO_SPARE", "measurement_noise", "standard_normal"]

NO_SPARE = (False, 0.0)  # the spare state after a seed


@njit(cache=True, fastmath=FASTMATH, nogil=True)
def standard_normal(has_spare: bool, spare: float) -> tuple[float, bool, float]:
    """One standard normal draw from numba's generator of this thread.

    Parameters
    ----------
    has_spare : bool
        Whether ``spare`` holds the second draw of the last pair.
    spare : float
        That draw.

    Returns
    -------
    z : float
        The draw.
    has_spare : bool
        Whether a spare is kept for the next call.
    spare : float
        That spare (0 if none).
    """
    if has_spare:
        return spare, False, 0.0
    while True:  # Marsaglia's polar method, as numba.cpython.randomimpl._gauss_pair_impl
        x1 = 2.0 * np.random.random() - 1.0  # noqa: NPY002 - numba's compiled generator
        x2 = 2.0 * np.random.random() - 1.0  # noqa: NPY002
        r2 = x1 * x1 + x2 * x2
        if r2 < 1.0 and r2 != 0.0:
            break
    f = math.sqrt(-2.0 * math.log(r2) / r2)
    return f * x2, True, f * x1  # numba returns the second of the pair and keeps the first


@njit(cache=True, fastmath=FASTMATH, nogil=True)
def measurement_noise(noise, has_spare: bool, spare: float) -> tuple[float, float, bool, float]:
    """The noise of one joint's measurement: on q, then on q̇ (the order of the draws).

    Parameters
    ----------
    noise : ndarray, shape (2,)
        Standard deviations on q (rad) and q̇ (rad/s); a zero draws nothing.
    has_spare : bool
        The spare state of :func:`standard_normal`: whether a spare is kept.
    spare : float
        That spare.

    Returns
    -------
    nq : float
        The noise on q, rad.
    nv : float
        The noise on q̇, rad/s.
    has_spare : bool
        Whether a spare is kept for the next call.
    spare : float
        That spare (0 if none).
    """
    nq, nv = 0.0, 0.0
    if noise[0] > 0:
        z, has_spare, spare = standard_normal(has_spare, spare)
        nq = noise[0] * z
    if noise[1] > 0:
        z, has_spare, spare = standard_normal(has_spare, spare)
        nv = noise[1] * z
    return nq, nv, has_spare, spare
