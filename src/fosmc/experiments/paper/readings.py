"""Readings of what the paper leaves unstated, and how close each comes to its RMS table.

The paper gives its RMS errors (Section 6) but not the horizon, the initial
error, the control period or the window of the RMS. Each reading below is a
reasonable choice of those four; :func:`readings_table` runs each with fixed
gains (the paper's for AFoFxNTSM, the fairly tuned ones for ATDENTSM: gains
are never tuned toward the paper's numbers) and reports the distance to the
paper's row: the largest per-joint factor between ours and theirs, as
``max_i |ln(ours_i / paper_i)|``.

Initial states (q_d(0) = (0, 0, -1) rad):

- ``"literal"``: q(0) = (-0.2, -0.2, -0.2) rad as printed, so ε(0) = (-0.2, -0.2, 0.8);
- ``"offset"``: ε(0) = -0.2 rad on every joint (q(0) read as an offset from q_d(0));
- ``"zero"``: ε(0) = 0, the arm starting on the trajectory.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ... import control, metrics, robots, scenarios
from ...sim import SimulationDiverged
from ...simulation import simulate
from .published import PAPER_RMS

__all__ = ["INITIAL", "closest", "reading_scenario", "readings_table"]

INITIAL = {
    "literal": "q(0) = -0.2 rad, ε(0) = (-0.2, -0.2, 0.8)",
    "offset": "ε(0) = -0.2 rad per joint",
    "zero": "ε(0) = 0",
}
HORIZONS = (10.0, 20.0)
CONTROL_DTS = (1e-3, 1e-4)
RMS_WINDOWS = ("whole", "steady")


def reading_scenario(case: int, initial: str, horizon: float) -> scenarios.Scenario:
    """The paper's Case ``case`` with the initial state of reading ``initial``.

    Parameters
    ----------
    case : {1, 2}
        The paper's case.
    initial : {"literal", "offset", "zero"}
        See the module docstring.
    horizon : float
        Simulated time, s.

    Returns
    -------
    Scenario
        The scenario of that reading.
    """
    if initial not in INITIAL:
        raise ValueError(f"unknown initial reading {initial!r}; valid are {', '.join(INITIAL)}")
    sc = scenarios.paper_case(case, horizon)
    if initial == "literal":
        return sc
    qd0 = sc.reference_at([0.0])[0][0]
    q0 = qd0 - 0.2 if initial == "offset" else qd0.copy()
    return sc.replace(q0=q0, name=f"{sc.name}, {INITIAL[initial]}")


def distance(ours: tuple[float, ...], paper: tuple[float, ...]) -> float:
    """max_i |ln(ours_i / paper_i)|: 0 is a match, ln 2 = 0.69 a factor of two.

    Parameters
    ----------
    ours, paper : tuple of float
        Per-joint RMS values.
    """
    pairs = zip(ours, paper, strict=True)
    return max(abs(math.log(o / p)) if o > 0 else math.inf for o, p in pairs)


def readings_table(
    controllers: dict[str, control.Controller],
    *,
    dt: float = 1e-4,
    horizons: tuple[float, ...] = HORIZONS,
    control_dts: tuple[float, ...] = CONTROL_DTS,
    initials: tuple[str, ...] = tuple(INITIAL),
    t_w: float = metrics.T_W,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Case 2 under every reading, for each controller; one row per (controller, reading).

    Parameters
    ----------
    controllers : dict
        Label -> controller; a label that is a key of the paper's RMS table
        ("AFoFxNTSM", "ATDENTSM") is compared with its row.
    dt : float
        Plant step, s.
    horizons, control_dts, initials : tuple
        The readings to run (every combination); each run gives both RMS windows.
    t_w : float
        End of the start-up window, s.
    progress : callable, optional
        Called with a label before each simulation.

    Returns
    -------
    list of dict
        ``controller, initial, horizon, control_dt, window, rms (3), paper (3),
        distance, status``.
    """
    rows = []
    robot = robots.Puma560()
    for label, ctrl in controllers.items():
        paper = PAPER_RMS.get(label)
        for init, horizon, cdt in itertools.product(initials, horizons, control_dts):
            if progress is not None:
                progress(f"reading {label} {init} {horizon:g} s {cdt:g} s")
            sc = reading_scenario(2, init, horizon)
            try:
                res = simulate(robot, ctrl, sc, dt=dt, control_dt=cdt)
            except SimulationDiverged:
                res = None
            for win in RMS_WINDOWS:
                r = [math.nan] * 3 if res is None else metrics.rms(res, win, t_w).tolist()
                rows.append(
                    {
                        "controller": label,
                        "initial": init,
                        "horizon": horizon,
                        "control_dt": cdt,
                        "window": win,
                        "rms": r,
                        "paper": list(paper) if paper else None,
                        "distance": distance(tuple(r), paper)
                        if paper and res is not None
                        else math.nan,
                        "status": "ok" if res is not None else "diverged",
                    }
                )
    return rows


def closest(rows: list[dict], controller: str) -> dict | None:
    """The row of ``controller`` nearest to the paper's (least distance), or None.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`readings_table`.
    controller : str
        The label.

    Returns
    -------
    dict or None
        The nearest row, or None if ``rows`` has none of ``controller``.
    """
    mine = [r for r in rows if r["controller"] == controller and np.isfinite(r["distance"])]
    return min(mine, key=lambda r: r["distance"]) if mine else None
