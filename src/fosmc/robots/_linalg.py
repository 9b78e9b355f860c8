"""Small dense linear algebra for the compiled loop (n <= ~10, no allocation in LAPACK)."""

from numba import njit


@njit(cache=True)
def cholesky_solve(A, b, L, out):
    """Solve A x = b for symmetric positive definite A (n, n); ``L`` is (n, n) scratch.

    Root-free LDLᵀ factorisation (Golub & Van Loan, Matrix Computations, 4th ed.,
    §4.1): the strict lower part of ``L`` holds w_ij = l_ij d_j, its diagonal the
    reciprocals 1/d_j, so that every step is a multiplication: no square roots
    and one division per pivot (its speed against a classical Cholesky: the
    README's robot section). Raises if a pivot is not positive (a non-finite or
    not positive definite matrix).
    """
    n = b.shape[0]
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k] * L[k, k]  # L[j, k] holds w_jk = l_jk d_k
        if not d > 0.0:
            raise ValueError("inertia matrix is not positive definite")
        inv = 1.0 / d
        L[j, j] = inv
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k] * L[k, k]
            L[i, j] = s  # w_ij = l_ij d_j
    # forward: L y = b, with l_ik = w_ik / d_k = L[i, k] * L[k, k]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * L[k, k] * out[k]
        out[i] = s
    for i in range(n):
        out[i] *= L[i, i]  # D z = y
    for i in range(n - 1, -1, -1):  # Lᵀ x = z
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * L[i, i] * out[k]
        out[i] = s


@njit(cache=True, inline="always")
def solve3_entries(a, p, r, d, e, f, b0, b1, b2):
    """Solve [[a, p, r], [p, d, e], [r, e, f]] x = b; returns (x0, x1, x2, ok).

    Symmetric positive definite, by the adjugate with one refinement step: one
    division and no chain of pivots. The adjugate alone is not backward stable
    (its error grows like cond^1.5 eps); one step of iterative refinement,
    x += adj(A) (b - A x) / det, brings it to the cond eps of LDLᵀ
    (tests/robots/test_linalg.py). ``ok`` is False, and x meaningless, if
    Sylvester's criterion (a > 0, a d - p² > 0, det > 0) fails, or if
    det < 1e-6 a d f (Hadamard's ratio, small only for an ill-conditioned
    matrix; an inertia matrix is far from it): :func:`spd_solve` then falls
    back to LDLᵀ.
    """
    c00 = d * f - e * e
    c01 = r * e - p * f
    c02 = p * e - r * d
    c11 = a * f - r * r
    c12 = p * r - a * e
    c22 = a * d - p * p
    det = a * c00 + p * c01 + r * c02
    ok = a > 0.0 and c22 > 0.0 and det > 1e-6 * a * d * f
    inv = 1.0 / det if ok else 0.0
    x0 = (c00 * b0 + c01 * b1 + c02 * b2) * inv
    x1 = (c01 * b0 + c11 * b1 + c12 * b2) * inv
    x2 = (c02 * b0 + c12 * b1 + c22 * b2) * inv
    r0 = b0 - (a * x0 + p * x1 + r * x2)
    r1 = b1 - (p * x0 + d * x1 + e * x2)
    r2 = b2 - (r * x0 + e * x1 + f * x2)
    return (
        x0 + (c00 * r0 + c01 * r1 + c02 * r2) * inv,
        x1 + (c01 * r0 + c11 * r1 + c12 * r2) * inv,
        x2 + (c02 * r0 + c12 * r1 + c22 * r2) * inv,
        ok,
    )


@njit(cache=True, inline="always")
def spd_solve(A, b, L, out):
    """Solve A x = b, A symmetric positive definite; ``L`` is (n, n) scratch.

    n = 3 by the adjugate (:func:`solve3_entries`), which inside the RK4 stage of the
    simulator is faster than LDLᵀ, whose pivots form a chain of dependent
    divisions (the figures: the README's robot section); any other n by
    :func:`cholesky_solve`. ``b`` may be ``out``.
    """
    if b.shape[0] == 3:
        x0, x1, x2, ok = solve3_entries(
            A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2], b[0], b[1], b[2]
        )
        if ok:
            out[0], out[1], out[2] = x0, x1, x2
            return
    cholesky_solve(A, b, L, out)
