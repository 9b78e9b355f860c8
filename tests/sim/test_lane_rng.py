"""fosmc.sim._lane_rng: each lane draws numba's stream for its seed, to the bit."""

import numpy as np
import pytest
from numba import njit

from fosmc.sim._lane_rng import MT_N, lane_measurement_noise, mt_double, mt_seed
from fosmc.sim.normal import measurement_noise


@njit
def _numba_uniforms(seed, out):
    np.random.seed(seed)  # noqa: NPY002 - numba's generator, the reference
    for i in range(out.shape[0]):
        out[i] = np.random.random()  # noqa: NPY002


@njit
def _lane_uniforms(seed, out):
    MT, IDX = np.zeros((3, MT_N), dtype=np.uint64), np.zeros(3, dtype=np.int64)
    mt_seed(MT, IDX, 0, seed + 1)  # other lanes, other seeds: they must not interfere
    mt_seed(MT, IDX, 1, seed)
    mt_seed(MT, IDX, 2, seed + 2)
    for i in range(out.shape[0]):
        out[i] = mt_double(MT, IDX, 1)
        mt_double(MT, IDX, 0)


@njit
def _numba_noise(seed, noise, out):
    np.random.seed(seed)  # noqa: NPY002 - numba's generator, the reference
    has, spare = False, 0.0
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1], has, spare = measurement_noise(noise, has, spare)


@njit
def _lane_noise(seed, noise, out):
    MT, IDX = np.zeros((2, MT_N), dtype=np.uint64), np.zeros(2, dtype=np.int64)
    spare = np.zeros((2, 2))
    mt_seed(MT, IDX, 1, seed)
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1] = lane_measurement_noise(noise, MT, IDX, spare, 1)


@pytest.mark.parametrize("seed", [0, 1, 9, 12345, 2**31 - 1, 2**32 - 1])
def test_the_uniforms_are_numbas(seed):
    a, b = np.empty(2 * MT_N + 7), np.empty(2 * MT_N + 7)  # through two twists
    _numba_uniforms(seed, a)
    _lane_uniforms(seed, b)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("noise", [(1e-4, 1e-3), (1e-4, 0.0), (0.0, 2e-3)])
def test_the_measurement_noise_is_the_single_runs(noise):
    a, b = np.empty((3001, 2)), np.empty((3001, 2))  # odd: a spare is left over
    _numba_noise(7, np.array(noise), a)
    _lane_noise(7, np.array(noise), b)
    np.testing.assert_array_equal(a, b)
    assert (a[:, 0] != 0).all() == (noise[0] > 0)
