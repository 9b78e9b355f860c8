r"""AFoNTSM: adaptive fractional-order non-singular fast terminal SMC.

After Nojavanzadeh & Badamchizadeh, "Adaptive fractional-order non-singular
fast terminal sliding mode control for robot manipulators", IET Control Theory
& Applications 10(13), 2016 (the paper's ref. [31]). Their exact law could
not be checked here; this is our reading, which keeps its named features:

- a fractional fast-terminal surface, linear plus terminal term under a
  fractional integral:
  s = ė + k1 D^(α-1) ε + k2 D^(α-1) sig^γ(ε),  0 < α < 1, 0 < γ < 1,
  non-singular because ε̇ is never raised to a negative power;
- the equivalent control on the nominal model, with the derivative of the
  surface's fractional terms, k1 D^α ε + k2 D^α sig^γ(ε);
- an adaptive switching gain K̂ with dead zone, dK̂/dt = η ‖s‖ if ‖s‖ > ω,
  and a linear reaching term k3 s:
  τ = ĥ + M̂ (q̈_d - k1 D^α ε - k2 D^α sig^γ(ε) - k3 s - K̂ sat(s/φ)).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from .._inline import allocation_free
from ..fractional import StreamingOperator
from ..fractional.compiled import stream_step
from ..law import ControllerKernel, LawOps
from ._common import law_doc, model_torque, sig, switch
from .base import Controller, register


class AFoNTSMGains(NamedTuple):
    """Gains of :func:`afontsm_law`; ``control_dt`` is the adaptation's Euler step.

    Attributes
    ----------
    k1, k2, k3, gamma, eta, omega, phi, control_dt : float
        The law's gains, read by name (the controller's fields of those names).
    """

    k1: float
    k2: float
    k3: float
    gamma: float
    eta: float
    omega: float
    phi: float
    control_dt: float


@allocation_free
@njit(cache=True)
@law_doc
def afontsm_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """One tick; ``ops`` holds D^(α-1) and D^α of ε, then of sig^γ(ε) (const: coefficients)."""
    n = q.shape[0]
    k1, k2, k3, gam, eta, omega = g.k1, g.k2, g.k3, g.gamma, g.eta, g.omega
    phi, L = g.phi, g.control_dt
    c, st = ops.const, ops.state
    e = scratch[0]
    ge = scratch[1]
    ie = scratch[2]
    de = scratch[3]
    for i in range(n):
        e[i] = q[i] - qr[i]
        ge[i] = sig(e[i], gam)
    stream_step(c[0], st[0], e, ie)
    stream_step(c[1], st[1], e, de)
    for i in range(n):
        s[i] = qd[i] - qdr[i] + k1 * ie[i]
    ns = 0.0
    stream_step(c[2], st[2], ge, ie)
    for i in range(n):
        s[i] += k2 * ie[i]
        ns += s[i] * s[i]
    ns = ns**0.5
    stream_step(c[3], st[3], ge, ie)
    u = scratch[4]
    for i in range(n):
        u[i] = qddr[i] - k1 * de[i] - k2 * ie[i] - k3 * s[i] - adapt[0] * switch(s[i], phi)
    model_torque(M, h, u, tau)
    if ns > omega:
        adapt[0] += L * eta * ns


@register
@dataclasses.dataclass(frozen=True)
class AFoNTSM(Controller):
    """Adaptive fractional-order non-singular fast terminal SMC (our reading of ref. [31]).

    Parameters
    ----------
    k1, k2 : float
        Surface gains of the linear and terminal fractional terms, > 0.
    gamma : float
        Terminal exponent γ, 0 < γ < 1.
    alpha : float
        Fractional order α, 0 < α < 1.
    k3 : float
        Linear reaching gain, >= 0.
    eta : float
        Adaptation rate of K̂, > 0.
    omega : float
        Dead zone of the adaptation, > 0.
    phi : float
        Boundary layer of sat(s/φ), >= 0 (0 gives sign).
    tol : float
        SOE kernel tolerance.
    """

    name = "AFoNTSM"
    k1: float = 10.0
    k2: float = 5.0
    gamma: float = 0.7
    alpha: float = 0.9
    k3: float = 20.0
    eta: float = 5.0
    omega: float = 0.05
    phi: float = 0.01
    tol: float = 1e-8
    RANGES: ClassVar[dict] = {
        "k1": (0.0, None, True, False),
        "k2": (0.0, None, True, False),
        "gamma": (0.0, 1.0, True, True),
        "alpha": (0.0, 1.0, True, True),
        "k3": (0.0, None, False, False),
        "eta": (0.0, None, True, False),
        "omega": (0.0, None, True, False),
        "phi": (0.0, None, False, False),
        "tol": (0.0, 1.0, True, True),
    }

    @classmethod
    def paper(cls) -> AFoNTSM:
        """Default gains (ref. [31]'s PUMA gains are not available here).

        Returns
        -------
        AFoNTSM
            The controller with its default gains.
        """
        return cls()

    def _lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The compiled law, :class:`AFoNTSMGains`, four fractional operators, K̂(0) = 0."""
        const, state = [], []
        for order in (self.alpha - 1.0, self.alpha, self.alpha - 1.0, self.alpha):
            op = StreamingOperator(order, control_dt, "soe", horizon=max(horizon, control_dt),
                                   tol=self.tol, channels=n_dof)  # fmt: skip
            const.append(op.coefficients)
            state.append(op.state.copy())
        g = self.gain_tuple(AFoNTSMGains, control_dt=control_dt)
        return ControllerKernel(afontsm_law, g, LawOps(tuple(const), tuple(state)), np.zeros(1))
