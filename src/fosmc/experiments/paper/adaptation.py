"""Does the adaptation of AFoFxNTSM, eq. (34), do its job? What it covers, and for how long it runs.

The estimates l̂1..l̂3 of (34) are meant to grow until
l̂1 + l̂2 ‖q‖ + l̂3 ‖q̇‖² covers the bound of Assumption 1, eq. (8),
‖𝔖‖ = ‖M⁻¹(q) (τ_f + τ_d)‖. They grow only while ‖s‖ > ω (the dead zone).
:func:`adaptation_report` measures, on a finished run, how long the
adaptation was active, what the estimates reached, and what fraction of the
run they covered ‖𝔖‖.
"""

from __future__ import annotations

import numpy as np

from ...robots.base import Manipulator
from ...scenarios import Scenario
from ...sim import SimulationResult

__all__ = ["adaptation_report", "uncertainty_norm"]


def uncertainty_norm(
    res: SimulationResult, robot: Manipulator, scenario: Scenario, stride: int = 10
) -> tuple[np.ndarray, np.ndarray]:
    """‖𝔖(t)‖ = ‖M⁻¹(q)(τ_f + τ_d)‖ along the run (eqs. 6 and 8), rad/s².

    Parameters
    ----------
    res : SimulationResult
        The run.
    robot : Manipulator
        The true plant (its M).
    scenario : Scenario
        The run's scenario (its τ_f + τ_d).
    stride : int
        Every ``stride``-th sample is evaluated.

    Returns
    -------
    (t, norm)
        Times and ‖𝔖‖ at them.
    """
    if int(stride) != stride or stride < 1:
        raise ValueError(f"stride must be a positive integer, got {stride!r}")
    idx = np.arange(0, res.time.size, int(stride))
    ext = np.empty((idx.size, res.q.shape[1]))
    for m, k in enumerate(idx):
        scenario.external(res.time[k], res.q[k], res.qd[k], scenario.external_params, ext[m])
    acc = np.linalg.solve(robot.mass_matrix(res.q[idx]), ext[..., None])[..., 0]
    return res.time[idx], np.linalg.norm(acc, axis=1)


def adaptation_report(
    res: SimulationResult, robot: Manipulator, scenario: Scenario, omega: float, stride: int = 10
) -> dict[str, float]:
    """What the adaptive law (34) did on ``res``.

    Parameters
    ----------
    res : SimulationResult
        A run of AFoFxNTSM (``res.adaptive`` holds l̂1..l̂3).
    robot : Manipulator
        The true plant.
    scenario : Scenario
        The run's scenario.
    omega : float
        The dead zone ω of (34).
    stride : int
        Sample stride of the ‖𝔖‖ evaluation.

    Returns
    -------
    dict
        ``time_outside`` (s with ‖s‖ > ω), ``last_outside`` (the last such
        time, s), ``l_hat_final`` (3 values), ``bound_max`` (max over the run
        of ‖𝔖‖), ``bound_mean``, ``estimate_final`` (l̂1 + l̂2‖q‖ + l̂3‖q̇‖² at
        the end), ``estimate_max`` (its max over the run), ``coverage`` (the
        fraction of the sampled times at which the estimate >= ‖𝔖‖), and
        ``cover_ratio`` = estimate_final / bound_max.
    """
    ns = np.linalg.norm(res.s, axis=1)
    outside = ns > omega
    dt = float(res.time[1] - res.time[0])
    _, bound = uncertainty_norm(res, robot, scenario, stride)
    idx = np.arange(0, res.time.size, int(stride))
    lh = res.adaptive
    est = lh[:, 0] + lh[:, 1] * np.linalg.norm(res.q, axis=1) + lh[:, 2] * np.sum(res.qd**2, axis=1)
    return {
        "time_outside": float(np.count_nonzero(outside) * dt),
        "last_outside": float(res.time[outside][-1]) if outside.any() else 0.0,
        "l_hat_final": [float(v) for v in lh[-1]],
        "bound_max": float(bound.max()),
        "bound_mean": float(bound.mean()),
        "estimate_final": float(est[-1]),
        "estimate_max": float(est.max()),
        "coverage": float(np.mean(est[idx] >= bound)),
        "cover_ratio": float(est[-1] / bound.max()) if bound.max() > 0 else float("inf"),
    }
