"""The whole-signal fractional operator, ``derivative``."""

from __future__ import annotations

import numpy as np

from .._validation import check_choice, check_positive, check_signal
from . import arrays
from .methods import METHODS, check_order
from .streaming import StreamingOperator

__all__ = ["derivative"]


def derivative(
    x: np.ndarray,
    dt: float,
    order: float,
    method: str = "gl",
    kind: str = "rl",
    *,
    tol: float = 1e-8,
    horizon: float | None = None,
    band: tuple[float, float] = (1e-3, 1e3),
    n_sections: int = 5,
) -> np.ndarray:
    r"""Fractional derivative (``order > 0``) or integral (``order < 0``) of a sampled signal.

    Parameters
    ----------
    x : array_like of real numbers, shape (N,) or (N, k)
        Samples ``x[n] = x(n dt)``, from ``t = 0``; each column is a channel.
        Integers and floats, all finite.
    dt : float
        Sampling period, s.
    order : float
        Order in ``[-1, 1]`` (the method may restrict it further: ``"l1"``
        takes ``[0, 1]``, ``"trapezoid"`` takes ``[-1, 0]``).
    method : {"gl", "l1", "trapezoid", "soe", "oustaloup"}, default "gl"
        ``"gl"``: full-memory Grünwald–Letnikov by zero-padded FFT, O(N log N),
        order 1. ``"l1"``: L1 scheme, order ``2 - order``. ``"trapezoid"``:
        product-trapezoid rule for integrals, order 2. ``"soe"``: the bounded
        memory operator of :class:`StreamingOperator`, compiled, O(N P).
        ``"oustaloup"``: Oustaloup's filter (band-limited; no convergence in dt).
    kind : {"rl", "caputo"}, default "rl"
        Riemann–Liouville (the paper's Definition 1) or Caputo.
    tol : float, default 1e-8
        SOE kernel tolerance.
    horizon : float, optional
        SOE kernel horizon; defaults to the length of the signal.
    band, n_sections
        Oustaloup band (rad/s) and order N.

    Returns
    -------
    ndarray, same shape as ``x``

    Raises
    ------
    TypeError
        If ``x`` holds complex numbers (no method here is defined for them; a
        cast would silently drop the imaginary part: apply the operator to
        ``x.real`` and ``x.imag`` separately, it is linear), booleans, strings
        or Python objects.
    ValueError
        If ``x`` has the wrong shape, is empty or holds a NaN or infinite
        sample; or if ``dt``, ``order``, ``method`` or ``kind`` is invalid.

    Examples
    --------
    The half-integral of 1 is :math:`2\sqrt{t/\pi}`:

    >>> import numpy as np
    >>> t = np.arange(1001) * 1e-3
    >>> y = derivative(np.ones_like(t), 1e-3, -0.5, method="trapezoid")
    >>> bool(abs(y[-1] - 2 / np.sqrt(np.pi)) < 1e-12)
    True
    """
    check_choice("method", method, METHODS)
    order = check_order(order, method)
    kind = check_choice("kind", kind, ("rl", "caputo"))
    dt = check_positive("dt", dt)
    xa = check_signal("x", x)
    caputo = kind == "caputo"
    if order == 0.0:
        return xa.copy()
    if method == "gl":
        return arrays.gl(xa, dt, order, caputo)
    if method == "l1":
        return arrays.l1(xa, dt, order, caputo)
    if method == "trapezoid":
        return arrays.trapezoid(xa, dt, order)
    channels = 1 if xa.ndim == 1 else xa.shape[1]
    if horizon is None:
        horizon = max(xa.shape[0] - 1, 1) * dt
    op = StreamingOperator(
        order,
        dt,
        method,
        kind=kind,
        horizon=horizon,
        tol=tol,
        channels=channels,
        band=band,
        n_sections=n_sections,
    )
    return op.run(xa)
