"""Small compiled helpers shared by the control laws."""

from numba import njit

from ..law import LawOps


@njit(cache=True, inline="always")
def sgn(x):
    """sign(x), with sign(0) = 0."""
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@njit(cache=True, inline="always")
def sig(x, p):
    """sig^p(x) = |x|^p sign(x)."""
    return abs(x) ** p * sgn(x)


@njit(cache=True, inline="always")
def switch(x, phi):
    """sign(x), or the boundary-layer saturation sat(x / phi) when phi > 0."""
    if phi <= 0.0:
        return sgn(x)
    y = x / phi
    return 1.0 if y > 1.0 else (-1.0 if y < -1.0 else y)


@njit(cache=True, inline="always")
def model_torque(M, h, u, tau):
    """τ = ĥ + M̂ u: the desired acceleration u through the nominal model."""
    n = h.shape[0]
    for i in range(n):
        acc = h[i]
        for j in range(n):
            acc += M[i, j] * u[j]
        tau[i] = acc


def no_ops() -> LawOps:
    """No constants and no state, for laws without fractional operators or memory."""
    return LawOps((), ())


LAW_PARAMETERS = """

    Parameters
    ----------
    g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch
        The compiled law's arguments (:mod:`fosmc.control.base`): gains,
        constants and state, measured state, reference, nominal model,
        estimates, torque (in: as applied; out: commanded), s and scratch.
    """


def law_doc(law):
    """Append the one description of a compiled law's arguments to ``law``'s docstring.

    Applied to the Python function, under ``@njit``, so that numba's dispatcher
    carries the whole docstring.

    Parameters
    ----------
    law : function
        A law of the signature of :mod:`fosmc.control.base`.

    Returns
    -------
    function
        ``law``, its docstring extended.
    """
    law.__doc__ = (law.__doc__ or "").rstrip() + LAW_PARAMETERS
    return law
