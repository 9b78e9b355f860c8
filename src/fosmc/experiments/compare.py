"""Every registered controller on the same plant, scenario and horizon, with the same metrics."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import control, metrics, robots, scenarios
from .._io import atomic_savefig, atomic_write_text
from ..sim import SimulationDiverged, SimulationResult
from ..simulation import simulate

__all__ = ["ComparisonRow", "compare", "write_comparison"]

SETTLE = 1e-2  # rad, threshold of the settling time


@dataclasses.dataclass
class ComparisonRow:
    """One controller's metrics (NaN where the run failed; ``status`` says why).

    ``rms``, ``peak_torque``, ``chattering`` and ``control_effort`` are over the
    whole run; the ``*_startup`` and ``*_steady`` fields over [0, T_w) and
    [T_w, T] (:data:`fosmc.metrics.T_W`; NaN if the run is not longer than T_w).

    Attributes
    ----------
    controller : str
        The controller's name.
    rms : list of float
        RMS tracking error per joint, rad (:func:`fosmc.metrics.rms`).
    settling_time : float
        Time after which every joint's error stays within 0.01 rad, s.
    peak_torque : float
        max |τ_i| over the joints, N m.
    chattering : float
        Chattering index, mean over the joints, (N m)/s.
    control_effort : float
        ∫ τᵀτ dt, (N m)² s.
    status : str
        ``"ok"``, or why the run failed.
    rms_steady, peak_torque_startup, peak_torque_steady, chattering_steady : float
        The same metrics (RMS as a mean over the joints) in one window.
    """

    controller: str
    rms: list[float]
    settling_time: float
    peak_torque: float
    chattering: float
    control_effort: float
    status: str = "ok"
    rms_steady: float = math.nan
    peak_torque_startup: float = math.nan
    peak_torque_steady: float = math.nan
    chattering_steady: float = math.nan


def _row(name: str, res: SimulationResult) -> ComparisonRow:
    row = ComparisonRow(
        name,
        [float(v) for v in metrics.rms(res)],
        float(np.max(metrics.settling_time(res, SETTLE))),
        float(np.max(metrics.peak_torque(res))),
        float(np.mean(metrics.chattering(res))),
        metrics.control_effort(res),
    )
    if res.time[-1] > metrics.T_W:
        m = metrics.summary(res)
        row = dataclasses.replace(
            row,
            rms_steady=m["rms_steady"],
            peak_torque_startup=m["peak_tau_startup"],
            peak_torque_steady=m["peak_tau_steady"],
            chattering_steady=m["chattering_steady"],
        )
    return row


def compare(
    case: int = 2,
    *,
    horizon: float = 20.0,
    dt: float = 1e-4,
    control_dt: float = 1e-3,
    names: Sequence[str] | None = None,
    robot=None,
    progress=None,
    overrides: dict | None = None,
) -> tuple[list[ComparisonRow], dict[str, SimulationResult]]:
    """Run each controller's ``.paper()`` gains on the paper's Case ``case``.

    Parameters
    ----------
    case : {1, 2}
        The paper's scenario.
    horizon, dt, control_dt : float
        Simulation settings, s.
    names : sequence of str, optional
        Controllers to run; default every registered one.
    robot : Manipulator, optional
        The plant; default the AKB PUMA 560. An arm with other than 3 joints
        tracks :func:`fosmc.scenarios.joint_sinusoid` instead of the paper's case.
    overrides : dict, optional
        Controller name -> gains to change from ``.paper()`` (for instance the
        ATDENTSM ``mbar`` of another arm).
    progress : callable, optional
        Called with each controller's name before its run.

    Returns
    -------
    rows, results
        One row per controller (a diverged run gets NaN metrics and its
        message as ``status``), and the results of the runs that finished.
    """
    robot = robots.Puma560() if robot is None else robot
    if robot.n_dof == 3:
        sc = scenarios.paper_case(case, horizon)
    else:  # another arm: a joint sinusoid, no disturbance
        sc = scenarios.joint_sinusoid(robot.n_dof, horizon=horizon)
    rows, results = [], {}
    for name in names or control.available():
        if progress is not None:
            progress(name)
        ctrl = control.get(name).paper().replace(**(overrides or {}).get(name, {}))
        try:
            res = simulate(robot, ctrl, sc, dt=dt, control_dt=control_dt)
        except SimulationDiverged as exc:
            nan = math.nan
            rows.append(ComparisonRow(name, [nan] * robot.n_dof, nan, nan, nan, nan, str(exc)))
            continue
        results[name] = res
        rows.append(_row(name, res))
    return rows, results


def to_markdown(rows: list[ComparisonRow]) -> str:
    """The table as Markdown."""
    n = len(rows[0].rms)
    head = (
        "| controller | "
        + " | ".join(f"RMS q{j + 1} (rad)" for j in range(n))
        + f" | settling to {SETTLE:g} rad (s) | peak abs(τ) (N m) | chattering (N m/s)"
        " | effort (N² m² s) | steady RMS, mean (rad) | peak abs(τ) start-up / steady (N m)"
        " | steady chattering (N m/s) | status |"
    )
    lines = [head, "|" + "---|" * (n + 9)]
    for r in rows:
        cells = [f"{v:.4g}" for v in r.rms]
        settle = "not within horizon" if r.settling_time == math.inf else f"{r.settling_time:.3g}"
        cells += [settle, f"{r.peak_torque:.4g}", f"{r.chattering:.4g}",
                  f"{r.control_effort:.4g}", f"{r.rms_steady:.3g}",
                  f"{r.peak_torque_startup:.4g} / {r.peak_torque_steady:.4g}",
                  f"{r.chattering_steady:.4g}",
                  "ok" if r.status == "ok" else "diverged"]  # fmt: skip
        lines.append(f"| {r.controller} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def to_csv(rows: list[ComparisonRow]) -> str:
    """The table as CSV."""
    n = len(rows[0].rms)
    cols = ["controller", *(f"rms_q{j + 1}" for j in range(n)), "settling_time",
            "peak_torque", "chattering", "control_effort", "rms_steady", "peak_torque_startup",
            "peak_torque_steady", "chattering_steady", "status"]  # fmt: skip
    out = [",".join(cols)]
    for r in rows:
        vals = [r.controller, *(repr(v) for v in r.rms), repr(r.settling_time),
                repr(r.peak_torque), repr(r.chattering), repr(r.control_effort),
                repr(r.rms_steady), repr(r.peak_torque_startup), repr(r.peak_torque_steady),
                repr(r.chattering_steady), '"' + r.status.replace('"', "'") + '"']  # fmt: skip
        out.append(",".join(vals))
    return "\n".join(out) + "\n"


def write_comparison(
    rows: list[ComparisonRow], results: dict[str, SimulationResult], out: str | Path,
    case: int, fmt: str = "png", *, name: str | None = None, title: str | None = None,
) -> list[Path]:  # fmt: skip
    """Write the table (CSV, Markdown) and the overlay plots into ``out``; return the paths.

    Parameters
    ----------
    rows, results
        What :func:`compare` returned.
    out : path
        Output folder.
    case : int
        The paper's case that ran.
    fmt : str
        Figure format.
    name : str, optional
        File stem after ``compare_``; default ``case<case>``. Another arm than
        the PUMA tracks no case of the paper: give its name (``compare_ur5.csv``).
    title : str, optional
        What ran, for the figure titles; default ``Case <case>``.

    Returns
    -------
    list of Path
        The files written: the CSV and Markdown tables, then the figures.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"compare_{name or f'case{case}'}"
    heading = title or f"Case {case}"
    paths = [out / f"{stem}.csv", out / f"{stem}.md"]
    atomic_write_text(paths[0], to_csv(rows))
    atomic_write_text(paths[1], to_markdown(rows))
    import matplotlib.pyplot as plt

    from ..plots import overlay, small_multiples

    for signal, label in (("error", "error (rad)"), ("tau", "torque (N m)")):
        title = f"{heading}: {label} of every controller"
        if len(results) > 3:  # many runs: one column each, not lines over each other
            fig = small_multiples(results, signal, label, title,
                                  clip_percentile=99 if signal == "tau" else None,
                                  unit="N m" if signal == "tau" else "rad")  # fmt: skip
        else:
            fig = overlay(results, signal, label, title,
                          clip_percentile=99 if signal == "tau" else None,
                          symlog=1e-4 if signal == "error" else None, unit="N m")  # fmt: skip
        p = out / f"{stem}_{signal}.{fmt}"
        atomic_savefig(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
