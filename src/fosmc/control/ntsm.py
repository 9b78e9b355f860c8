"""Non-singular terminal sliding mode, after Feng, Yu & Man (2002)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from .._inline import allocation_free
from ..law import ControllerKernel
from ._common import law_doc, model_torque, no_ops, sig, switch
from .base import Controller, register


class NTSMGains(NamedTuple):
    """Gains of :func:`ntsm_law`.

    Attributes
    ----------
    beta, rho, eta, phi : float
        The law's gains, read by name (the controller's fields of those names).
    """

    beta: float
    rho: float
    eta: float
    phi: float


@allocation_free
@njit(cache=True)
@law_doc
def ntsm_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """s = e + (1/β) sig^ρ(ė), 1 < ρ = p/q < 2;  τ = M̂ (q̈_d - (β/ρ) sig^(2-ρ)(ė) - η sign(s)) + ĥ.

    Feng, Yu & Man, "Non-singular terminal sliding mode control of rigid
    manipulators", Automatica 38(12), 2002, eqs. (6) and (13), with f and B
    from the nominal model.
    """
    n = q.shape[0]
    beta, rho, eta, phi = g.beta, g.rho, g.eta, g.phi
    u = scratch[0]
    for i in range(n):
        e = q[i] - qr[i]
        ed = qd[i] - qdr[i]
        s[i] = e + sig(ed, rho) / beta
        u[i] = qddr[i] - (beta / rho) * sig(ed, 2.0 - rho) - eta * switch(s[i], phi)
    model_torque(M, h, u, tau)


@register
@dataclasses.dataclass(frozen=True)
class NTSM(Controller):
    """Non-singular terminal sliding mode (Feng, Yu & Man 2002) on the nominal model.

    Parameters
    ----------
    beta : float
        Surface gain β, > 0.
    rho : float
        Exponent ρ = p/q with p, q odd in the original, 1 < ρ < 2.
    eta : float
        Switching gain η (rad/s²), > 0.
    phi : float
        Boundary-layer width of the switching term; 0 gives sign(s).
    """

    name = "NTSM"
    beta: float = 10.0
    rho: float = 5.0 / 3.0
    eta: float = 20.0
    phi: float = 0.0
    RANGES: ClassVar[dict] = {
        "beta": (0.0, None, True, False),
        "rho": (1.0, 2.0, True, True),
        "eta": (0.0, None, True, False),
        "phi": (0.0, None, False, False),
    }

    @classmethod
    def paper(cls) -> NTSM:
        """Default gains (not in the paper): β = 10, ρ = 5/3, η = 20.

        Returns
        -------
        NTSM
            The controller with its default gains.
        """
        return cls()

    def _lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The compiled law, :class:`NTSMGains`, no state."""
        return ControllerKernel(ntsm_law, self.gain_tuple(NTSMGains), no_ops(), np.zeros(0))
