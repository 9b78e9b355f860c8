"""Computed-torque PD control: the model-based reference."""

from __future__ import annotations

import dataclasses
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from .._inline import allocation_free
from ..law import ControllerKernel
from ._common import law_doc, model_torque, no_ops
from .base import Controller, register


class PDGains(NamedTuple):
    """Gains of :func:`computed_torque_law`.

    Attributes
    ----------
    kp, kd : float
        The law's gains, read by name (the controller's fields of those names).
    """

    kp: float
    kd: float


@allocation_free
@njit(cache=True)
@law_doc
def computed_torque_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """τ = M̂ (q̈_d - K_d ė - K_p e) + ĥ (Spong, Hutchinson & Vidyasagar 2006, §8.3).

    ``s`` reports ė + (K_p/K_d) e, the error dynamics' own sliding-like variable.
    """
    n = q.shape[0]
    kp, kd = g.kp, g.kd
    u = scratch[0]
    for i in range(n):
        e = q[i] - qr[i]
        ed = qd[i] - qdr[i]
        u[i] = qddr[i] - kd * ed - kp * e
        s[i] = ed + (kp / kd) * e
    model_torque(M, h, u, tau)


@register
@dataclasses.dataclass(frozen=True)
class ComputedTorquePD(Controller):
    """Computed-torque control with PD error feedback (inverse dynamics).

    Parameters
    ----------
    kp : float
        Proportional gain K_p (1/s²), > 0.
    kd : float
        Derivative gain K_d (1/s), > 0. The defaults, K_p = 400 and K_d = 40,
        place both error poles at -20 rad/s (critically damped).
    """

    name = "ComputedTorquePD"
    kp: float = 400.0
    kd: float = 40.0
    RANGES: ClassVar[dict] = {"kp": (0.0, None, True, False), "kd": (0.0, None, True, False)}

    @classmethod
    def paper(cls) -> ComputedTorquePD:
        """Default gains (the paper has no such baseline): poles at -20 rad/s.

        Returns
        -------
        ComputedTorquePD
            The controller with its default gains.
        """
        return cls()

    def _lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The compiled law, :class:`PDGains`, no state."""
        return ControllerKernel(computed_torque_law, self.gain_tuple(PDGains), no_ops(),
                                np.zeros(0))  # fmt: skip
