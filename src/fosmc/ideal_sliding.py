r"""The ideal sliding motion s ≡ 0 of surface (9), solved with full memory.

On the manifold s = 0 of surface (9) each joint obeys eq. (12),

    ε̇ = -δ1 sig^β1(ε) - δ2 sig^β2(ε) - δ3 I^(1-α) ε,    ε(0) = ε0,

with sig^p(x) = |x|^p sign(x) and I^(1-α) ε(t) = Γ(1-α)^-1 ∫_0^t (t-τ)^(-α) ε(τ) dτ
the Riemann–Liouville integral D^(α-1) of (9) (the printed δ1^(1/β1) √|ε| sign(ε)
is δ1 sig^β1(ε), as the term β1 δ1 |ε|^(β1-1) ε̇ of (10) confirms).
:func:`solve_ideal_sliding` solves (12) on a uniform grid by full-memory product
integration, independently of the sum-of-exponentials operators of
:mod:`fosmc.fractional` used by the simulator; :func:`fixed_time_study` measures
how long ε takes to settle, against the bound T1 of eq. (18).

Where the proof (13)–(18) fails
-------------------------------
With V1 = ½ εᵀε (13), eqs. (14)–(15) are right:
V̇1 = -Σ_i (δ1 |ε_i|^(β1+1) + δ2 |ε_i|^(β2+1) + δ3 ε_i I^(1-α) ε_i). The passage
from (15) to (16) drops the last term, which would need ε(t) I^(1-α)ε(t) ≥ 0 at
every t. (It also bounds Σ_i |ε_i|^(β2+1) below by ‖ε‖^(β2+1), false for
β2 + 1 > 2 when several joints are nonzero; that costs only a factor
n^(1-(β2+1)/2) and does not matter for one joint.) It is not sign-definite: I^(1-α)ε(t) is a
weighted mean of the *past* of ε, and nothing ties its sign to that of the
present ε(t) (Lemma 2 is about D^(α1) sign(s), not this; the positivity of
∫_0^T ε I^(1-α)ε dt holds only integrated over [0, T], not pointwise as (16)
requires). When ε first reaches 0 at t_c, I^(1-α)ε(t_c) > 0 because it
remembers the positive excursion, so ε̇(t_c) = -δ3 I^(1-α)ε(t_c) ≠ 0: ε = 0 is
not invariant for (12), ε crosses it, and V̇1 = ε ε̇ > 0 right after. A system
with memory has its past as part of its state; a function of the present ε
alone, such as V1, cannot be a Lyapunov function for it, so (16)–(18) do not
follow and T1 is no bound on the settling of (12). With δ3 = 0 (the ablation) (12) is a
memoryless ODE, (16) holds with equality, and its exact settling time
∫_0^ε0 dε / (δ1 ε^β1 + δ2 ε^β2) ≤ 0.880 s stays below T1 = 1.029 s for every ε0.

Measured at the gains of Section 5.1 (δ1 = δ2 = δ3 = 6, β1 = 0.8, β2 = 1.9,
α = 0.9), h = 1e-3 s: from ε0 = 1 rad, ε crosses 0 at t_c = 0.276 s with
I^(1-α)ε(t_c) = 0.028 rad s^0.1 (ε̇ = -0.17 rad/s), undershoots to -5.1e-3 rad
at 0.38 s, and V̇1 peaks at +2.4e-4 rad²/s at 0.30 s. Afterwards ε is slaved to
the memory, δ1 |ε|^β1 ≈ δ3 |I^(1-α)ε| (within 1 % after 5 s), and the memory
decays only algebraically, like t^(-α) (the tail of the kernel), so
|ε| ∝ t^(-α/β1) = t^(-1.125): ε never reaches 0 again in finite time.

How the settling time scales with ε0
------------------------------------
|ε| stays below θ once the memory has decayed to (δ1/δ3) θ^β1. The memory left
by the first excursion is linear in ε0 as long as δ2 sig^β2 does not dominate
(I^(1-α)ε(t_c)/ε0 = 0.029, 0.031, 0.028 for ε0 = 0.01, 0.1, 1 rad; 0.014 at
10 rad), whereas the terminal term that drives ε to 0 near the origin scales
with |ε|^β1, not with ε0. With a memory ∝ Q t^(-α), Q = ∫ε dt the net area of
the excursion, the settling time grows like (δ3 Q / (δ1 θ^β1))^(1/α): roughly
as ε0^(1/α) for moderate ε0, and as θ^(-β1/α) = θ^(-0.89) in the threshold.
Measured to θ = 1e-3 rad: 0.095, 0.20, 1.38 and 7.17 s from ε0 = 0.01, 0.1, 1
and 10 rad (18.2 s from 100 rad, at h = 5e-4 s), against 0.12, 0.31, 0.54 and
0.65 s with δ3 = 0 and T1 = 1.03 s; to θ = 1e-4 rad, 10.1 s from 1 rad (7.3
times the 1e-3 value, where θ^(-β1/α) predicts 7.7).

The closed loop of :mod:`fosmc.sim` shows the same motion: its s, recomputed
from the simulated ε with :func:`rl_integral`, agrees with the simulator's s to
2e-5 of its peak, and joint 1 (ε̇(0) = 0) settles to 1e-3 rad in 1.50 s from
1 rad (ideal 1.38 s) and in 0.102 s from 0.01 rad (ideal 0.095 s), the excess
coming from the reaching phase. The project sweep's criterion ‖ε‖ < 1e-3 over
three joints (2.4 s from 1 rad) is |ε| < 1e-3/√3 per joint, which the ideal
motion meets at 2.19 s. The slow settling is a property of surface (9).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from ._validation import check_positive, check_range

__all__ = [
    "ORDER",
    "FixedTimeRow",
    "IdealSliding",
    "first_crossing",
    "fixed_time_study",
    "rl_integral",
    "settling_time",
    "solve_ideal_sliding",
    "t1_bound",
]

#: Order of accuracy of :func:`solve_ideal_sliding` and :func:`rl_integral` in ``h``.
ORDER = 2


class IdealSliding(NamedTuple):
    """Solution of eq. (12) on the grid t_k = k h, k = 0..N.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Times, s.
    eps : ndarray, shape (N + 1,)
        Error ε(t_k), rad.
    memory : ndarray, shape (N + 1,)
        The Riemann–Liouville integral I^(1-α) ε(t_k) = D^(α-1) ε of eq. (9), rad s^(1-α).
    rate : ndarray, shape (N + 1,)
        ε̇(t_k), the right-hand side of eq. (12) at the computed ε and memory, rad/s.
    """

    t: np.ndarray
    eps: np.ndarray
    memory: np.ndarray
    rate: np.ndarray


class FixedTimeRow(NamedTuple):
    """One initial error of :func:`fixed_time_study`.

    Attributes
    ----------
    magnitude : float
        ε(0), rad.
    t_paper : float
        Settling time of eq. (12) with the given δ3, s (inf if not within the horizon).
    t_ablation : float
        Settling time of eq. (12) with δ3 = 0, s.
    T1 : float
        The bound of eq. (18), s.
    t_cross : float
        First zero crossing of ε with the given δ3, s (inf if none).
    undershoot : float
        Most negative ε / ε(0) with the given δ3.
    vdot_max : float
        Largest V̇1 = ε ε̇ (eq. 14) with the given δ3, rad²/s; > 0 contradicts (16).
    """

    magnitude: float
    t_paper: float
    t_ablation: float
    T1: float
    t_cross: float
    undershoot: float
    vdot_max: float


# --- product-trapezoid weights --------------------------------------------------------------
@njit(cache=True)
def _second_differences(p: float, n: int) -> np.ndarray:
    """c_k = (k+1)^p - 2 k^p + (k-1)^p for k = 1..n-1 (c_0 = 0), without cancellation.

    For k ≥ 2, c_k = k^p [expm1(p log1p(1/k)) + expm1(p log1p(-1/k))].
    """
    c = np.zeros(n)
    if n > 1:
        c[1] = 2.0**p - 2.0
    for k in range(2, n):
        x = 1.0 / k
        c[k] = k**p * (math.expm1(p * math.log1p(x)) + math.expm1(p * math.log1p(-x)))
    return c


@njit(cache=True)
def _first_weight(nu: float, n: int) -> float:
    """a_(0,n) = (n-1)^(ν+1) - (n-ν-1) n^ν, without cancellation."""
    if n == 1:
        return nu
    x = 1.0 / n
    p = nu + 1.0
    return n**p * (math.expm1(p * math.log1p(-x)) + p * x)


@njit(cache=True)
def _rl(y: np.ndarray, h: float, order: float) -> np.ndarray:
    """The product-trapezoid sum of :func:`rl_integral`, O(N²)."""
    n = y.shape[0] - 1
    c = _second_differences(order + 1.0, n + 1)
    g = h**order / math.gamma(order + 2.0)
    out = np.zeros(n + 1)
    for k in range(1, n + 1):
        acc = _first_weight(order, k) * y[0] + y[k]
        for j in range(1, k):
            acc += c[k - j] * y[j]
        out[k] = g * acc
    return out


def rl_integral(y: np.ndarray, h: float, order: float) -> np.ndarray:
    r"""Riemann–Liouville integral I^order y (eq. 1, a = 0) of samples on a uniform grid.

    Product trapezoidal rule: y is interpolated linearly between samples and the
    weakly singular kernel (t-τ)^(order-1) / Γ(order) is integrated exactly, so

        I^ν y(t_n) ≈ h^ν / Γ(ν+2) [a_(0,n) y_0 + Σ_(j=1)^(n-1) c_(n-j) y_j + y_n],

    a_(0,n) = (n-1)^(ν+1) - (n-ν-1) n^ν, c_k = (k+1)^(ν+1) - 2 k^(ν+1) + (k-1)^(ν+1).
    Exact for piecewise-linear y; O(h²) for smooth y. Cost O(N²).

    Parameters
    ----------
    y : array_like, shape (N + 1,)
        Samples y(k h), k = 0..N.
    h : float
        Step, > 0.
    order : float
        ν > 0; ν = 1 - α gives D^(α-1) of surface (9).

    Returns
    -------
    ndarray, shape (N + 1,)
        I^ν y(k h); the first entry is 0.

    Raises
    ------
    ValueError
        If ``y`` is not a finite 1-D array, or ``h`` or ``order`` is not positive.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> bool(np.allclose(rl_integral(t, 0.1, 0.5), t**1.5 / math.gamma(2.5)))
    True
    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 1 or not np.all(np.isfinite(y)):
        raise ValueError(f"y must be a finite 1-D array with at least one sample, got {y!r}")
    h = check_positive("h", h)
    order = check_positive("order", order)
    return _rl(np.ascontiguousarray(y), h, order)


# --- the solver ------------------------------------------------------------------------------
@njit(cache=True)
def _implicit_step(r: float, a: float, b1: float, beta1: float, b2: float, beta2: float) -> float:
    """The root x of a x + b1 sig^β1(x) + b2 sig^β2(x) = r, for a > 0 and b1, b2 ≥ 0.

    The left side is strictly increasing, so the root is unique and has the sign
    of r. With |x| = e^u, ψ(u) = log(a e^u + b1 e^(β1 u) + b2 e^(β2 u)) - log|r| is
    convex and increasing (a log-sum-exp of affine functions of u); Newton's method
    started to the right of the root, at the smallest of the roots of the three
    terms taken alone, decreases monotonically to it, even where sig^β1 is not
    Lipschitz (x near 0).
    """
    if r == 0.0:
        return 0.0
    ar = abs(r)
    u = math.log(ar / a)
    if b1 > 0.0:
        u = min(u, math.log(ar / b1) / beta1)
    if b2 > 0.0:
        u = min(u, math.log(ar / b2) / beta2)
    lr = math.log(ar)
    for _ in range(100):
        y = math.exp(u)
        t0 = a * y
        t1 = b1 * y**beta1 if b1 > 0.0 else 0.0
        t2 = b2 * y**beta2 if b2 > 0.0 else 0.0
        phi = t0 + t1 + t2
        psi = math.log(phi) - lr
        if psi <= 0.0:
            break
        du = psi * phi / (t0 + beta1 * t1 + beta2 * t2)
        u -= du
        if du <= 4e-16 * max(1.0, abs(u)):
            break
    return math.copysign(math.exp(u), r)


@njit(cache=True)
def _terminal(x: float, d1: float, b1: float, d2: float, b2: float) -> float:
    """-δ1 sig^β1(x) - δ2 sig^β2(x)."""
    ax = abs(x)
    return -math.copysign(d1 * ax**b1 + d2 * ax**b2, x)


@njit(cache=True)
def _solve(
    eps0: float, d1: float, d2: float, d3: float, b1: float, b2: float, alpha: float, h: float,
    n: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """ε, I^(1-α)ε and ε̇ on k h, k = 0..n, for :func:`solve_ideal_sliding`."""
    nu = 2.0 - alpha  # order of the integral in the Volterra form
    mu = 1.0 - alpha  # order of D^(α-1) in (9)
    c_nu = _second_differences(nu + 1.0, n + 1)
    c_mu = _second_differences(mu + 1.0, n + 1)
    g_nu = d3 * h**nu / math.gamma(nu + 2.0)
    g_mu = h**mu / math.gamma(mu + 2.0)
    eps = np.zeros(n + 1)
    mem = np.zeros(n + 1)
    rate = np.zeros(n + 1)
    eps[0] = eps0
    rate[0] = _terminal(eps0, d1, b1, d2, b2)
    cum = 0.5 * h * rate[0]  # h (f_0 / 2 + f_1 + ... + f_(k-1)), trapezoid of ∫ f
    for k in range(1, n + 1):
        hist = 0.0
        if d3 > 0.0:
            hist = _first_weight(nu, k) * eps0
            for j in range(1, k):
                hist += c_nu[k - j] * eps[j]
        x = _implicit_step(eps0 + cum - g_nu * hist, 1.0 + g_nu, 0.5 * h * d1, b1, 0.5 * h * d2, b2)
        eps[k] = x
        f = _terminal(x, d1, b1, d2, b2)
        cum += h * f
        m = _first_weight(mu, k) * eps0 + x
        for j in range(1, k):
            m += c_mu[k - j] * eps[j]
        mem[k] = g_mu * m
        rate[k] = f - d3 * mem[k]
    return eps, mem, rate


def solve_ideal_sliding(
    eps0: float,
    delta1: float,
    delta2: float,
    delta3: float,
    beta1: float,
    beta2: float,
    alpha: float,
    horizon: float,
    h: float,
) -> IdealSliding:
    r"""Solve eq. (12), ε̇ = -δ1 sig^β1(ε) - δ2 sig^β2(ε) - δ3 I^(1-α) ε, ε(0) = eps0.

    This is the motion on s ≡ 0 of surface (9) for one joint (the joints
    decouple). Integrating (12) once, with I^1 I^(1-α) = I^(2-α), gives the
    Volterra equation

        ε(t) = ε0 + ∫_0^t f(ε(τ)) dτ - δ3 I^(2-α) ε(t),   f(ε) = -δ1 sig^β1(ε) - δ2 sig^β2(ε),

    which is discretised with the full memory (no kernel compression): the
    trapezoidal rule for ∫ f and the product trapezoidal rule (see
    :func:`rl_integral`) for I^(2-α). Both are implicit in ε_k; the scalar
    equation for ε_k is monotone and is solved by a safeguarded Newton
    iteration (:func:`_implicit_step`), which copes with sig^β1 being
    non-Lipschitz at 0 and with the stiffness of δ2 sig^β2 at large ε. The
    scheme is of order 2 (:data:`ORDER`) in h; the cost is O(N²) with
    N = horizon / h.

    Parameters
    ----------
    eps0 : float
        ε(0), rad.
    delta1, delta2, delta3 : float
        Gains δ1, δ2, δ3 ≥ 0 of (9) (0 switches a term off, e.g. the ablation δ3 = 0).
    beta1, beta2 : float
        Exponents, 0 < β1 < 1 < β2.
    alpha : float
        Fractional order, 0 < α < 1; (9) uses D^(α-1) = I^(1-α).
    horizon : float
        Final time, s; an integer multiple of ``h``.
    h : float
        Step, s.

    Returns
    -------
    IdealSliding
        Times, ε, the memory I^(1-α)ε and ε̇ on the grid.

    Raises
    ------
    ValueError
        If a parameter is outside its range or ``horizon / h`` is not an integer.

    Examples
    --------
    >>> r = solve_ideal_sliding(1.0, 6.0, 6.0, 6.0, 0.8, 1.9, 0.9, horizon=2.0, h=1e-3)
    >>> round(settling_time(r.t, r.eps, 1e-3), 2)  # T1 of (18) is 1.03 s
    1.38
    """
    eps0 = check_range("eps0", eps0)
    d1 = check_range("delta1", delta1, 0.0)
    d2 = check_range("delta2", delta2, 0.0)
    d3 = check_range("delta3", delta3, 0.0)
    b1 = check_range("beta1", beta1, 0.0, 1.0, lo_open=True, hi_open=True)
    b2 = check_range("beta2", beta2, 1.0, lo_open=True)
    a = check_range("alpha", alpha, 0.0, 1.0, lo_open=True, hi_open=True)
    horizon = check_positive("horizon", horizon)
    h = check_positive("h", h)
    n = round(horizon / h)
    if n < 1 or not math.isclose(n * h, horizon, rel_tol=1e-9):
        raise ValueError(
            f"horizon must be a positive integer multiple of h, got {horizon!r}, {h!r}"
        )
    eps, mem, rate = _solve(eps0, d1, d2, d3, b1, b2, a, h, n)
    return IdealSliding(h * np.arange(n + 1), eps, mem, rate)


# --- measurements ----------------------------------------------------------------------------
def _check_series(t: object, x: object) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.size < 1 or x.shape != t.shape:
        raise ValueError(f"t and eps must be 1-D of one length, got shapes {t.shape}, {x.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError("t and eps must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, x


def settling_time(t: np.ndarray, eps: np.ndarray, threshold: float) -> float:
    """First time after which |ε| stays below ``threshold`` (inf if it never does).

    The last sample with |ε| ≥ threshold and the next one are joined linearly
    and the crossing of the threshold is returned, so the result converges
    with the step of ``t`` rather than being rounded up to the next sample.

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing times, s.
    eps : array_like, shape (N,)
        Error samples.
    threshold : float
        θ > 0.

    Returns
    -------
    float
        ``t[0]`` if |ε| < θ throughout, inf if the last sample is not below θ.

    Raises
    ------
    ValueError
        If the arrays are not finite, 1-D, of one length, with t increasing, or θ ≤ 0.

    Examples
    --------
    >>> settling_time([0.0, 1.0, 2.0, 3.0], [1.0, 0.5, 0.1, 0.0], 0.3)
    1.5
    """
    t, x = _check_series(t, eps)
    thr = check_positive("threshold", threshold)
    x = np.abs(x)
    above = np.nonzero(x >= thr)[0]
    if above.size == 0:
        return float(t[0])
    k = int(above[-1])
    if k + 1 >= t.size:
        return math.inf
    frac = (x[k] - thr) / (x[k] - x[k + 1])
    return float(t[k] + frac * (t[k + 1] - t[k]))


def first_crossing(t: np.ndarray, eps: np.ndarray) -> float:
    """First time at which ε changes sign, interpolated linearly (inf if it never does).

    Parameters
    ----------
    t, eps : array_like, shape (N,)
        Strictly increasing times and the samples of ε.

    Returns
    -------
    float
        ``t[0]`` if ε(t[0]) = 0.

    Raises
    ------
    ValueError
        As :func:`settling_time`.

    Examples
    --------
    >>> first_crossing([0.0, 1.0, 2.0], [1.0, 0.5, -0.5])
    1.5
    """
    t, x = _check_series(t, eps)
    if x[0] == 0.0:
        return float(t[0])
    idx = np.nonzero(np.sign(x) != np.sign(x[0]))[0]
    if idx.size == 0:
        return math.inf
    k = int(idx[0])
    return float(t[k - 1] + x[k - 1] / (x[k - 1] - x[k]) * (t[k] - t[k - 1]))


def t1_bound(delta1: float, delta2: float, beta1: float, beta2: float) -> float:
    r"""T1 of eq. (18): 2 / (2^((β1+1)/2) δ1 (1-β1)) + 2 / (2^((β2+1)/2) δ2 (β2-1)).

    It is Lemma 1, eq. (4), applied to (17), i.e. V̇1 ≤ -ξ1 V1^η1 - ξ2 V1^η2 with
    ξ_i = 2^((β_i+1)/2) δ_i and η_i = (β_i+1)/2.

    Parameters
    ----------
    delta1, delta2 : float
        δ1, δ2 > 0.
    beta1, beta2 : float
        0 < β1 < 1 < β2.

    Returns
    -------
    float
        T1, s.

    Examples
    --------
    >>> round(t1_bound(6.0, 6.0, 0.8, 1.9), 4)
    1.0287
    """
    d1 = check_range("delta1", delta1, 0.0, lo_open=True)
    d2 = check_range("delta2", delta2, 0.0, lo_open=True)
    b1 = check_range("beta1", beta1, 0.0, 1.0, lo_open=True, hi_open=True)
    b2 = check_range("beta2", beta2, 1.0, lo_open=True)
    xi1, eta1 = 2 ** ((b1 + 1) / 2) * d1, (b1 + 1) / 2
    xi2, eta2 = 2 ** ((b2 + 1) / 2) * d2, (b2 + 1) / 2
    return 1 / (xi1 * (1 - eta1)) + 1 / (xi2 * (eta2 - 1))


def fixed_time_study(
    magnitudes: Sequence[float] = (1e-3, 1e-2, 1e-1, 1.0, 10.0),
    horizon: float = 10.0,
    h: float = 1e-3,
    threshold: float = 1e-3,
    *,
    delta1: float = 6.0,
    delta2: float = 6.0,
    delta3: float = 6.0,
    beta1: float = 0.8,
    beta2: float = 1.9,
    alpha: float = 0.9,
) -> tuple[FixedTimeRow, ...]:
    r"""Settling time of the ideal sliding motion (12) against T1 of eq. (18).

    For each ε0 in ``magnitudes``, eq. (12) is solved by
    :func:`solve_ideal_sliding` with the given δ3 and with δ3 = 0 (the
    ablation of the fractional term), and the time after which |ε| < θ is
    measured by :func:`settling_time`. The defaults are the gains of Section
    5.1; at the default h and horizon the study takes well under a second and
    halving h moves the settling times by less than 0.1 %.

    Parameters
    ----------
    magnitudes : sequence of float
        Initial errors ε0 > 0, rad ((12) is odd in ε, so the sign does not matter).
    horizon : float, default 10
        Simulated time, s; a settling time beyond it is reported as inf.
    h : float, default 1e-3
        Step, s.
    threshold : float, default 1e-3
        θ, rad. With ε0 = θ the settling time is 0 by definition.
    delta1, delta2, delta3, beta1, beta2, alpha : float
        Gains of (9).

    Returns
    -------
    tuple of FixedTimeRow
        One row per magnitude.

    Raises
    ------
    ValueError
        If a magnitude is not positive, or a parameter is out of range.

    Examples
    --------
    >>> rows = fixed_time_study((0.1, 1.0), horizon=2.0)
    >>> [(r.t_paper > r.T1, r.t_ablation < r.T1) for r in rows]
    [(False, True), (True, True)]
    """
    mags = [check_range("magnitude", m, 0.0, lo_open=True) for m in magnitudes]
    if not mags:
        raise ValueError("magnitudes must not be empty")
    thr = check_positive("threshold", threshold)
    t1 = t1_bound(delta1, delta2, beta1, beta2)
    rows = []
    for m in mags:
        p = solve_ideal_sliding(m, delta1, delta2, delta3, beta1, beta2, alpha, horizon, h)
        z = solve_ideal_sliding(m, delta1, delta2, 0.0, beta1, beta2, alpha, horizon, h)
        rows.append(
            FixedTimeRow(
                magnitude=m,
                t_paper=settling_time(p.t, p.eps, thr),
                t_ablation=settling_time(z.t, z.eps, thr),
                T1=t1,
                t_cross=first_crossing(p.t, p.eps),
                undershoot=float(np.min(p.eps) / m),
                vdot_max=float(np.max(p.eps * p.rate)),
            )
        )
    return tuple(rows)
