"""The result of a batch of closed loops: per-run status, metrics and the asked-for traces.

:class:`BatchResult` holds, for each of the B runs of :func:`fosmc.simulate_batch`,
its status (finished, or diverged with the time, reason and state, as
:class:`~fosmc.sim.SimulationDiverged` gives them), the metrics of
:func:`fosmc.metrics.summary` accumulated during the run (O(B) memory), the
time in saturation, and the full :class:`~fosmc.sim.SimulationResult` of the
runs that asked for one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._template import NONFINITE, OK, Q_BOUND, TAU_BOUND
from .result import SimulationDiverged, SimulationResult

__all__ = ["REASONS", "WINDOWS", "BatchResult"]

WINDOWS = ("startup", "steady", "whole")  # the order of the accumulators' first axis
REASONS = {
    NONFINITE: "non-finite state or torque",
    Q_BOUND: "tracking error beyond q_bound",
    TAU_BOUND: "torque beyond tau_bound",
}


@dataclasses.dataclass
class BatchResult:
    """B runs of one batch, index b = 0..B-1 in the order they were given.

    Attributes
    ----------
    status : ndarray (B,) of int
        0 for a run that reached the horizon, else the divergence code
        (1 non-finite, 2 beyond ``q_bound``, 3 beyond ``tau_bound``).
    step : ndarray (B,) of int
        The last step simulated (``n_steps``, or the step of the divergence).
    q, qd, tau : ndarray (B, n)
        The state and applied torque at that step.
    dt : float
        The plant step, s.
    horizon : float
        T, s.
    t_w, settle : float
        The end of the start-up window (s) and the settling band (rad) of the metrics.
    rms, peak_tau, chattering : ndarray (B, 3, n)
        Per window (:data:`WINDOWS`) and joint: as :func:`fosmc.metrics.rms`,
        :func:`~fosmc.metrics.peak_torque`, :func:`~fosmc.metrics.chattering`;
        NaN for a diverged run.
    effort : ndarray (B, 3)
        :func:`fosmc.metrics.control_effort` per window.
    settling : ndarray (B, n)
        :func:`fosmc.metrics.settling_time` of the error with band ``settle``.
    saturated : ndarray (B, n + 1)
        The fraction of samples at which each joint's torque is at its limit
        (|τ_i| >= τ_max,i (1 - 1e-9)), then that of any joint.
    traces : dict of int to SimulationResult
        The full result of each run that asked for it and did not diverge.
    loops : list of ClosedLoop
        Each run's checked settings (:meth:`settings` gives them as plain data).
    adaptive : ndarray (B, k)
        Each run's adaptive estimates at its last step (the last row of
        :attr:`SimulationResult.adaptive`); k = 0 for a law without any.
    """

    status: np.ndarray
    step: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    dt: float
    horizon: float
    t_w: float
    settle: float
    rms: np.ndarray
    peak_tau: np.ndarray
    chattering: np.ndarray
    effort: np.ndarray
    settling: np.ndarray
    saturated: np.ndarray
    traces: dict[int, SimulationResult]
    loops: list = dataclasses.field(repr=False)
    adaptive: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)), repr=False)

    def __len__(self) -> int:
        """The number of runs B."""
        return int(self.status.shape[0])

    @property
    def diverged(self) -> np.ndarray:
        """Whether each run diverged, (B,) bool."""
        return self.status != OK

    @property
    def time(self) -> np.ndarray:
        """The time of each run's last step, s (its divergence time if it diverged), (B,)."""
        return self.step * self.dt

    def settings(self, b: int) -> dict:
        """Run ``b``'s settings, as :attr:`SimulationResult.settings` of its single run.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        dict
        """
        loop = self.loops[b]
        return loop.settings(type(loop.plant).__name__)

    def reason(self, b: int) -> str | None:
        """Why run ``b`` diverged, or None if it did not.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        str or None
        """
        return REASONS.get(int(self.status[b]))

    def error(self, b: int) -> SimulationDiverged | None:
        """Run ``b``'s divergence as the exception :func:`fosmc.simulate` raises; None if none.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        SimulationDiverged or None
        """
        if self.status[b] == OK:
            return None
        return SimulationDiverged(self.reason(b), float(self.time[b]), self.q[b], self.qd[b],
                                  self.tau[b])  # fmt: skip

    def summary(self, b: int) -> dict[str, float]:
        """Run ``b``'s metrics with the keys and values of :func:`fosmc.metrics.summary`.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        dict of str to float
            ``rms_<w>``, ``rms<j>_<w>``, ``peak_tau_<w>``, ``chattering_<w>``,
            ``effort_<w>`` for each window, and ``settling``; all NaN if it diverged.

        Raises
        ------
        IndexError
            If ``b`` is no run of the batch.
        """
        if not -len(self) <= b < len(self):
            raise IndexError(f"run {b} is not in a batch of {len(self)}")
        out: dict[str, float] = {}
        for w, win in enumerate(WINDOWS):
            r = self.rms[b, w]
            out[f"rms_{win}"] = float(np.mean(r))
            for j, v in enumerate(r):
                out[f"rms{j + 1}_{win}"] = float(v)
            out[f"peak_tau_{win}"] = float(np.max(self.peak_tau[b, w]))
            out[f"chattering_{win}"] = float(np.mean(self.chattering[b, w]))
            out[f"effort_{win}"] = float(self.effort[b, w])
        out["settling"] = float(np.max(self.settling[b]))
        return out

    def row(self, b: int) -> dict[str, object]:
        """Run ``b`` as one row of a study: its status, metrics and time in saturation.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        dict
            ``status`` ("ok" or the divergence's reason), ``time`` (its last
            step, s), then :meth:`summary` and :meth:`saturation`.
        """
        status = "ok" if self.status[b] == OK else self.reason(b)
        return {"status": status, "time": float(self.time[b]), **self.summary(b),
                **self.saturation(b)}  # fmt: skip

    def saturation(self, b: int) -> dict[str, object]:
        """Run ``b``'s time in saturation, as the realism study reports it.

        Parameters
        ----------
        b : int
            The run.

        Returns
        -------
        dict
            ``saturated`` (per joint, fractions of the samples), ``saturated_any``
            and ``saturated_seconds`` (that fraction times the horizon).
        """
        sat = self.saturated[b]
        return {"saturated": [float(x) for x in sat[:-1]], "saturated_any": float(sat[-1]),
                "saturated_seconds": float(sat[-1] * self.horizon)}  # fmt: skip


def finish(acc: tuple, status: np.ndarray, n_steps: int, dt: float) -> dict[str, np.ndarray]:
    """The metrics of each run from its accumulators (see :mod:`fosmc.sim._batch_template`).

    Parameters
    ----------
    acc : tuple of ndarray
        The batch's :class:`~fosmc.sim._batch_template.Accumulators` arrays, batch first.
    status : ndarray (B,)
        The runs' status (a diverged run gets NaN).
    n_steps : int
        Steps of a finished run (samples: n_steps + 1).
    dt : float
        The plant step, s.

    Returns
    -------
    dict
        ``rms``, ``peak_tau``, ``chattering``, ``effort``, ``settling``, ``saturated``.
    """
    sse, count, peak, tv, tfirst, effort, last_above, sat, _prev, tlast = acc
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.sqrt(sse / count[:, :, None])
        chat = tv / (tlast - tfirst)[:, :, None]
    settling = np.where(last_above < 0, 0.0, (last_above + 1) * dt)
    settling = np.where(last_above >= n_steps, np.inf, settling)
    out = {"rms": rms, "peak_tau": peak.copy(), "chattering": chat, "effort": effort.copy(),
           "settling": settling, "saturated": sat / (n_steps + 1)}  # fmt: skip
    bad = status != OK
    for v in out.values():
        v[bad] = np.nan
    return out
