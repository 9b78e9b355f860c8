r"""Lowering of streaming operators to the flat arrays of :mod:`._kernels`.

SOE recurrences
---------------
For a derivative of order :math:`0 < \alpha < 1` the operator is the L1
scheme (Caputo) with its history split off (Jiang et al., CiCP 2017, eq. 2.7
and Section 3):

.. math:: D^\alpha x(t_n) \approx \frac{x_n - x_{n-1}}{\Gamma(2-\alpha) h^\alpha}
          + \frac{1}{\Gamma(1-\alpha)} \sum_k w_k U_k(t_n),

where :math:`U_k(t_n) = \int_0^{t_{n-1}} e^{-s_k (t_n - s)} x'(s)\,ds` with
:math:`x'` piecewise constant, so that
:math:`U_k(t_{n+1}) = e^{-s_k h} U_k(t_n) + e^{-s_k h}\varphi_0(s_k h)(x_n - x_{n-1})`.
The RL kind adds :math:`x(0) t^{-\alpha}/\Gamma(1-\alpha)`, infinite at
:math:`t = 0`. Its first output (``start_gain``, ``coef[8]``, times :math:`x_0`) is
either the point value at :math:`t = h`, :math:`x_0 h^{-\alpha}/\Gamma(1-\alpha)`
(``first_sample="point"``, the default), or the mean over the first interval,
:math:`\frac{1}{h}\int_0^h x_0 t^{-\alpha}/\Gamma(1-\alpha)\,dt
= x_0 h^{-\alpha}/\Gamma(2-\alpha)` (``"mean"``, :math:`1/(1-\alpha)` times
larger). The mean is :math:`1/h` times the increment over :math:`[0, h]` of
:math:`I^{1-\alpha} x_0 = x_0 t^{1-\alpha}/\Gamma(2-\alpha)`, of which the RL
derivative is the derivative. Later outputs do not depend on the choice.

For an integral of order :math:`\mu = -\text{order} \in (0, 1]` it is the
product-trapezoidal rule (Diethelm, "The Analysis of Fractional Differential
Equations", 2010, Sec. 7.2; Garrappa 2015) with the same split: the local
interval gives :math:`h^\mu (x_n + \mu x_{n-1}) / \Gamma(\mu + 2)` and the
history, with :math:`x` piecewise linear, obeys
:math:`U_k \leftarrow e^{-z} U_k + h e^{-z}(\varphi_a(z) x_n + \varphi_b(z) x_{n-1})`,
:math:`z = s_k h`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import rgamma

from .._validation import check_choice
from . import _kernels as K
from .soe import soe_kernel
from .weights import gl_weights


def _phi0(z: np.ndarray) -> np.ndarray:
    """(1 - e^{-z}) / z, with the limit 1 at z = 0."""
    out = np.ones_like(z)
    nz = z > 0
    out[nz] = -np.expm1(-z[nz]) / z[nz]
    return out


def _phi_a(z: np.ndarray) -> np.ndarray:
    """int_0^1 e^{-z r} (1 - r) dr = (z - 1 + e^{-z}) / z^2, series for small z."""
    small = z < 0.05
    zs = z[small]
    out = np.empty_like(z)
    out[small] = 0.5 + zs * (-1 / 6 + zs * (1 / 24 + zs * (-1 / 120 + zs * (1 / 720 - zs / 5040))))
    zl = z[~small]
    out[~small] = (zl + np.expm1(-zl)) / zl**2
    return out


def _phi_b(z: np.ndarray) -> np.ndarray:
    """int_0^1 e^{-z r} r dr = (1 - e^{-z} - z e^{-z}) / z^2, series for small z."""
    small = z < 0.05
    zs = z[small]
    out = np.empty_like(z)
    out[small] = 0.5 + zs * (-1 / 3 + zs * (1 / 8 + zs * (-1 / 30 + zs * (1 / 144 - zs / 840))))
    zl = z[~small]
    out[~small] = (-np.expm1(-zl) - zl * np.exp(-zl)) / zl**2
    return out


def _header(method: int, size: int, *vals: float) -> np.ndarray:
    h = np.zeros(K.HEADER)
    h[0], h[1] = method, size
    h[2 : 2 + len(vals)] = vals
    return h


FIRST_SAMPLES = ("point", "mean")


def soe_plan(
    order: float,
    dt: float,
    horizon: float,
    tol: float,
    caputo: bool,
    first_sample: str = "point",
) -> tuple[np.ndarray, int]:
    """Coefficients of the SOE streaming operator; returns (coef, P).

    Parameters
    ----------
    order, dt, horizon, tol
        As for :class:`fosmc.fractional.StreamingOperator`.
    caputo : bool
        Caputo derivative (no RL term); no effect on integrals.
    first_sample : {"point", "mean"}, default "point"
        First output of an RL derivative, 0 < order < 1: the RL term
        x(0) t^-order / Γ(1-order) at t = h (``"point"``) or its mean over
        [0, h], x(0) h^-order / Γ(2-order) (``"mean"``); see the module
        docstring. ``"mean"`` is rejected for any other operator, which has no
        singular term at t = 0.

    Returns
    -------
    coef : ndarray
        The constants, laid out as in :mod:`fosmc.fractional._kernels`.
    P : int
        Number of exponentials of the SOE kernel.
    """
    check_choice("first_sample", first_sample, FIRST_SAMPLES)
    if first_sample == "mean" and (caputo or not 0.0 < order < 1.0):
        raise ValueError(
            "first_sample='mean' applies only to a Riemann-Liouville derivative of order "
            f"in (0, 1), got order={order:g}, kind={'caputo' if caputo else 'rl'!r}"
        )
    if order == 0.0:
        return _header(K.SOE, 0, 0.0, 0.0, 0.0, 0.0, dt, 1.0), 0
    if order > 0.0:
        beta = order
        c0 = dt ** (-order) * rgamma(2.0 - order)
        rl_gain = 0.0 if caputo else float(rgamma(1.0 - order))
        if order == 1.0:
            return _header(K.SOE, 0, 1.0 / dt, -1.0 / dt, 0.0, 1.0, dt, 0.0), 0
        ker = soe_kernel(beta, dt, horizon, tol)
        z = ker.exponents * dt
        decay = np.exp(-z)
        a = decay * _phi0(z)
        b = -a
        w = ker.weights * rgamma(1.0 - order)
        if first_sample == "mean":  # mean of x(0) t^-a / Gamma(1-a) over [0, h]
            start = dt ** (-order) * float(rgamma(2.0 - order))
        else:  # the RL term x(0) t^-a / Gamma(1-a) at t = h
            start = rl_gain * dt ** (-order)
        head = _header(K.SOE, ker.n_terms, c0, -c0, rl_gain, order, dt, 0.0, start)
    else:
        mu = -order
        ker = soe_kernel(1.0 - mu, dt, horizon, tol)
        z = ker.exponents * dt
        decay = np.exp(-z)
        a = dt * decay * _phi_a(z)
        b = dt * decay * _phi_b(z)
        w = ker.weights * rgamma(mu)
        c0 = dt**mu * rgamma(mu + 2.0)
        head = _header(K.SOE, ker.n_terms, c0, mu * c0, 0.0, 0.0, dt, 0.0)
    return np.concatenate([head, decay, a, b, w]), ker.n_terms


def gl_plan(order: float, dt: float, n_max: int, caputo: bool) -> np.ndarray:
    """Coefficients of the full-memory GL streaming operator, for ``n_max`` samples."""
    head = _header(K.GL, n_max, dt ** (-order), 1.0 if (caputo and order > 0) else 0.0)
    return np.concatenate([head, gl_weights(order, n_max)])


def oustaloup_zpk(
    order: float, band: tuple[float, float], n: int
) -> tuple[np.ndarray, np.ndarray, float]:
    r"""Zeros, poles and gain of Oustaloup's recursive approximation of :math:`s^\alpha`.

    :math:`s^\alpha \approx \omega_h^\alpha \prod_{k=-N}^{N} (s + \omega'_k)/(s + \omega_k)`,
    :math:`\omega'_k = \omega_b (\omega_h/\omega_b)^{(k + N + (1-\alpha)/2)/(2N+1)}`,
    :math:`\omega_k = \omega_b (\omega_h/\omega_b)^{(k + N + (1+\alpha)/2)/(2N+1)}`
    (Oustaloup, Levron, Mathieu & Nanot, IEEE TCAS-I 47(1), 2000, eqs. 13-15;
    the form of FOMCON's ``oustapp`` and of the ninteger toolbox).
    Returns the negated zeros and poles (corner frequencies, rad/s).
    """
    wb, wh = band
    k = np.arange(-n, n + 1)
    ratio = wh / wb
    zeros = wb * ratio ** ((k + n + 0.5 * (1 - order)) / (2 * n + 1))
    poles = wb * ratio ** ((k + n + 0.5 * (1 + order)) / (2 * n + 1))
    return zeros, poles, wh**order


def oustaloup_plan(
    order: float, dt: float, band: tuple[float, float], n: int, caputo: bool
) -> np.ndarray:
    """Coefficients of the Oustaloup filter, discretised section by section (Tustin).

    Each first-order section ``(s + z)/(s + p)`` is mapped by the bilinear
    transform on its own. The cascade of sections avoids the ill-conditioned
    polynomial (companion) form of the 2N+1-order transfer function.
    """
    zeros, poles, gain = oustaloup_zpk(order, band, n)
    c = 2.0 / dt
    sec = np.empty((zeros.size, 3))
    sec[:, 0] = (c + zeros) / (c + poles)
    sec[:, 1] = (zeros - c) / (c + poles)
    sec[:, 2] = (poles - c) / (c + poles)
    head = _header(K.OUSTALOUP, zeros.size, gain, 1.0 if (caputo and order > 0) else 0.0)
    return np.concatenate([head, sec.ravel()])


def initial_state(coef: np.ndarray, channels: int) -> np.ndarray:
    """A zeroed state array for ``channels`` independent channels."""
    return np.zeros(K.state_stride(coef) * channels)


def gl_capacity(dt: float, horizon: float) -> int:
    """Number of samples a full-memory operator needs for ``[0, horizon]``."""
    return math.floor(horizon / dt + 1e-9) + 2
