"""Conventional sliding-mode control, with an optional boundary layer."""

from __future__ import annotations

import dataclasses
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from .._inline import allocation_free
from ..law import ControllerKernel
from ._common import law_doc, model_torque, no_ops, switch
from .base import Controller, register


class SMCGains(NamedTuple):
    """Gains of :func:`smc_law`.

    Attributes
    ----------
    lam, k, phi : float
        The law's gains, read by name (the controller's fields of those names).
    """

    lam: float
    k: float
    phi: float


@allocation_free
@njit(cache=True)
@law_doc
def smc_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """s = ė + λ e;  τ = M̂ (q̈_d - λ ė - k sat(s/φ)) + ĥ (Slotine & Li 1991, §7.1–7.2)."""
    n = q.shape[0]
    lam, k, phi = g.lam, g.k, g.phi
    u = scratch[0]
    for i in range(n):
        e = q[i] - qr[i]
        ed = qd[i] - qdr[i]
        s[i] = ed + lam * e
        u[i] = qddr[i] - lam * ed - k * switch(s[i], phi)
    model_torque(M, h, u, tau)


@register
@dataclasses.dataclass(frozen=True)
class SMC(Controller):
    """Conventional sliding-mode control on the nominal model.

    Parameters
    ----------
    lam : float
        Surface slope λ (1/s), > 0.
    k : float
        Switching gain (rad/s²), > 0; it must exceed the bound of M̂⁻¹(τ_f + τ_d).
    phi : float
        Boundary-layer width φ of sat(s/φ); 0 gives the discontinuous sign(s).
    """

    name = "SMC"
    lam: float = 10.0
    k: float = 20.0
    phi: float = 0.0
    RANGES: ClassVar[dict] = {
        "lam": (0.0, None, True, False),
        "k": (0.0, None, True, False),
        "phi": (0.0, None, False, False),
    }

    @classmethod
    def paper(cls) -> SMC:
        """Default gains (not in the paper): λ = 10, k = 20, no boundary layer.

        Returns
        -------
        SMC
            The controller with its default gains.
        """
        return cls()

    def _lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The compiled law, :class:`SMCGains`, no state."""
        return ControllerKernel(smc_law, self.gain_tuple(SMCGains), no_ops(), np.zeros(0))
