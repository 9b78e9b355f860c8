"""The small SPD solvers of the compiled loop against numpy.linalg.solve."""

import numpy as np
import pytest

from fosmc.robots._linalg import cholesky_solve, spd_solve


def _random_spd(rng, n, cond):
    """A random SPD matrix with condition number ``cond``."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return q @ np.diag(np.geomspace(1.0, cond, n)) @ q.T


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
@pytest.mark.parametrize("cond", [1.0, 1e3, 1e8, 1e13])
def test_solvers_match_numpy(n, cond):
    rng = np.random.default_rng(n)
    for _ in range(50):
        A = _random_spd(rng, n, cond)
        b = rng.standard_normal(n)
        ref = np.linalg.solve(A, b)
        for solve in (spd_solve, cholesky_solve):
            x = np.empty(n)
            solve(A, b, np.empty((n, n)), x)
            # backward-stable bound: relative error about cond * eps
            assert np.linalg.norm(x - ref) <= 50 * cond * 1e-16 * np.linalg.norm(ref)


def test_spd_solve_in_place():
    A = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    b = np.array([1.0, -2.0, 0.5])
    ref = np.linalg.solve(A, b)
    spd_solve(A, b, np.empty((3, 3)), b)  # b is out
    np.testing.assert_allclose(b, ref, rtol=1e-14)


@pytest.mark.parametrize("n", [2, 3, 4])
@pytest.mark.parametrize("bad", ["indefinite", "nan"])
def test_not_positive_definite_raises(n, bad):
    A = np.eye(n)
    if bad == "indefinite":
        A[n - 1, n - 1] = -1.0
    else:
        A[0, 0] = np.nan
    with pytest.raises(ValueError, match="not positive definite"):  # n = 3: via LDLᵀ
        spd_solve(A, np.ones(n), np.empty((n, n)), np.empty(n))
