"""The settings a verdict is recomputed under: one choice varied at a time.

Each :class:`Setting` changes exactly one of the choices that the paper
leaves open or that the implementation had to make: the control period, the
fractional method, the first-sample treatment of the singular
Riemann–Liouville term, the horizon, the initial state, and the window of
the RMS. :func:`apply_controller` and :func:`setting_scenario` turn a setting
into the controller and scenario of a run; :func:`run_summaries` runs a set
of controllers under one setting.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ... import control, metrics, robots
from ...sim import SimulationDiverged, SimulationResult
from ...sim.many import Run, simulate_many
from .readings import INITIAL, reading_scenario

__all__ = ["BASE", "Setting", "apply_controller", "run_summaries", "setting_scenario", "toggles"]


@dataclasses.dataclass(frozen=True)
class Setting:
    """One set of the open choices.

    Parameters
    ----------
    label : str
        How the report names it.
    control_dt : float
        Control period, s.
    method : {"soe", "gl"}
        Fractional operators of FoFxNTSM and AFoFxNTSM.
    first_sample : {"point", "mean"}
        The value of ε(0) t^-α / Γ(1-α) at the first control tick: at t = h,
        or its mean over [0, h].
    horizon : float
        Simulated time, s.
    initial : {"literal", "offset", "zero"}
        Initial state, see :mod:`fosmc.experiments.paper.readings`.
    window : {"steady", "whole"}
        Window of the RMS error in the RMS claims.
    """

    label: str
    control_dt: float = 1e-3
    method: str = "soe"
    first_sample: str = "point"
    horizon: float = 20.0
    initial: str = "literal"
    window: str = "steady"

    def __post_init__(self) -> None:
        if self.method not in ("soe", "gl"):
            raise ValueError(f"method must be 'soe' or 'gl', got {self.method!r}")
        if self.first_sample not in ("point", "mean"):
            raise ValueError(f"first_sample must be 'point' or 'mean', got {self.first_sample!r}")
        if self.initial not in INITIAL:
            raise ValueError(f"initial must be one of {', '.join(INITIAL)}, got {self.initial!r}")
        if self.window not in ("steady", "whole"):
            raise ValueError(f"window must be 'steady' or 'whole', got {self.window!r}")

    def changes(self, base: Setting | None = None) -> dict:
        """The fields that differ from ``base`` (default :data:`BASE`), the label aside.

        Parameters
        ----------
        base : Setting, optional
            The reference setting.

        Returns
        -------
        dict
            Field name -> this setting's value, for each field that differs.
        """
        ref = BASE if base is None else base
        return {
            f.name: getattr(self, f.name)
            for f in dataclasses.fields(self)
            if f.name != "label" and getattr(self, f.name) != getattr(ref, f.name)
        }


BASE = Setting("base: control_dt 1e-3 s, SOE, first sample at t = h, 20 s, literal q(0)")


def toggles(base: Setting = BASE) -> tuple[Setting, ...]:
    """The settings that each change one choice of ``base``.

    The control period goes to 1e-4 s (or 1e-3 s if the base is finer), the
    method to GL, the first sample to the mean, the horizon to half, the initial
    state to ε(0) = -0.2 rad per joint, and the RMS window to the whole run.
    GL is full-memory: its cost grows as (horizon / control_dt)², so it keeps
    the base's control period, which must not be below 1e-3 s.

    Parameters
    ----------
    base : Setting
        The setting varied.

    Returns
    -------
    tuple of Setting
        One setting per changed choice, in the order above.
    """
    cdt = 1e-4 if base.control_dt >= 1e-3 else 1e-3
    half = base.horizon / 2
    out = [
        dataclasses.replace(base, label=f"control_dt {cdt:g} s", control_dt=cdt),
        dataclasses.replace(base, label="first sample: mean over [0, h]", first_sample="mean"),
        dataclasses.replace(base, label=f"horizon {half:g} s", horizon=half),
        dataclasses.replace(base, label="ε(0) = -0.2 rad per joint", initial="offset"),
        dataclasses.replace(base, label="RMS over the whole run", window="whole"),
    ]
    if base.control_dt >= 1e-3:
        out.insert(1, dataclasses.replace(base, label="fractional method GL", method="gl"))
    return tuple(out)


def apply_controller(ctrl: control.Controller, setting: Setting) -> control.Controller:
    """``ctrl`` with the setting's fractional method and first-sample treatment.

    Only FoFxNTSM and AFoFxNTSM have them; FxNTSM has no fractional operator and
    every other controller is returned unchanged.

    Parameters
    ----------
    ctrl : Controller
        The gains.
    setting : Setting
        The setting.

    Returns
    -------
    Controller
        ``ctrl``, or a copy of it with the setting's choices.
    """
    if isinstance(ctrl, control.FoFxNTSM) and not isinstance(ctrl, control.FxNTSM):
        return ctrl.replace(fractional_method=setting.method, first_sample=setting.first_sample)
    return ctrl


def setting_scenario(case: int, setting: Setting):
    """The scenario of Case ``case`` under ``setting`` (horizon and initial state).

    Parameters
    ----------
    case : {1, 2}
        The paper's case.
    setting : Setting
        The setting.

    Returns
    -------
    Scenario
        The scenario.
    """
    return reading_scenario(case, setting.initial, setting.horizon)


def _drift(res: SimulationResult) -> float:
    g = res.adaptive
    half = g[g.shape[0] // 2]
    return float(np.max((g[-1] - half) / np.maximum(np.abs(g[-1]), 1e-300)))


def run_summaries(
    runs: dict[str, tuple[int, control.Controller]],
    setting: Setting,
    *,
    dt: float = 1e-4,
    t_w: float = metrics.T_W,
    progress: Callable[[str], None] | None = None,
    keep: tuple[str, ...] = (),
) -> tuple[dict[str, dict], dict[str, SimulationResult]]:
    """Simulate every run under ``setting``; return each one's metrics.

    Parameters
    ----------
    runs : dict
        Name -> (case, controller).
    setting : Setting
        The setting.
    dt : float
        Plant step, s (at most the control period).
    t_w : float
        End of the start-up window, s.
    progress : callable, optional
        Called with a label before each simulation.
    keep : tuple of str
        Names whose full results are returned too.

    Returns
    -------
    (summaries, results)
        ``summaries[name]`` is :func:`fosmc.metrics.summary` plus ``status``,
        ``l_hat_growth`` (growth of the adaptive estimates over the second
        half, relative to their final value) and ``max_err_second_half``;
        ``results`` holds the runs named in ``keep``.
    """
    robot = robots.Puma560()
    out: dict[str, dict] = {}
    kept: dict[str, SimulationResult] = {}
    step = min(dt, setting.control_dt)
    if progress is not None:
        progress(f"{len(runs)} runs [{setting.label}]")
    batch = [Run(robot, apply_controller(ctrl, setting), setting_scenario(case, setting))
             for case, ctrl in runs.values()]  # fmt: skip
    # one compiled call for the runs of one law (the single run's loop: simulate's numbers)
    results = simulate_many(batch, dt=step, control_dt=setting.control_dt)
    for name, res in zip(runs, results, strict=True):
        if isinstance(res, SimulationDiverged):
            out[name] = {"status": "diverged", "reason": str(res)}
            continue
        m = {"status": "ok", **metrics.summary(res, t_w), "l_hat_growth": _drift(res)}
        m["l_hat_final"] = res.adaptive[-1].tolist()
        late = res.time > res.time[-1] / 2
        m["max_err_second_half"] = float(np.max(np.abs(res.error[late])))
        out[name] = m
        if name in keep:
            kept[name] = res
    return out, kept
