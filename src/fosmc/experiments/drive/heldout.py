"""Held-out validation of the configurations chosen on the real-drive fronts.

Each chosen configuration (controller, gains, estimator) is run again on
:data:`SEEDS` fresh seeds (``seeds_of(seed, SEEDS, offset=1)``: none of them a
seed of the search), on the drive it was tuned on and under conditions it was
not tuned for (:data:`VARIANTS`):

- 500 Hz and 200 Hz control (the estimators' and filters' cutoffs kept; a
  filtered difference's above the new Nyquist frequency is the raw difference);
- a 5 kg payload (in place of U(0, 2.5) kg), τ_f and τ_d ×5 (in place of ×2),
  50 % of the torque limits;
- the drive's estimator replaced by the realism study's filtered difference at
  20 Hz and at 200 Hz (a drive whose estimator someone else chose);
- the realism study's 20 s horizon in place of the search's 10 s (the steady
  window [1, 20] s in place of [1, 10] s: does a verdict hang on the window?).

Beside them run the realism study's reference rows on the same seeds: the
paper's AFoFxNTSM and ATDENTSM with its filtered TDE at 20 Hz, both with the
realism study's 50 Hz filtered difference. Every run is a row of
:func:`~fosmc.experiments.drive.trial.score` per (configuration, variant).
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

from ... import control
from ...sim import estimators
from ..realism import conditions as cd
from ..realism.controllers import TDE_CUTOFF
from . import space as sp
from .trial import DriveSettings, runs_of, seeds_of, simulate_trials

__all__ = ["SEEDS", "VARIANTS", "Config", "Variant", "baselines", "validate"]

SEEDS = 16


@dataclasses.dataclass(frozen=True)
class Variant:
    """A condition of the held-out validation: the search's drive with one thing changed.

    Attributes
    ----------
    key, label : str
        Identifier and the table's name for it.
    changes : dict
        Fields of the search's :class:`~fosmc.experiments.realism.conditions.Condition` changed.
    payload : float, optional
        A fixed payload, kg, in place of the condition's random one.
    cutoff : float, optional
        The estimator replaced by a filtered difference at this cutoff, Hz.
    horizon : float, optional
        Another horizon, s (the steady window is then [T_w, horizon]).
    """

    key: str
    label: str
    changes: dict = dataclasses.field(default_factory=dict)
    payload: float | None = None
    cutoff: float | None = None
    horizon: float | None = None


VARIANTS: tuple[Variant, ...] = (
    Variant("tuned", "as tuned (fresh seeds)"),
    Variant("rate_500", "500 Hz control", {"control_dt": 2e-3}),
    Variant("rate_200", "200 Hz control", {"control_dt": 5e-3}),
    Variant("payload_5", "5 kg payload", payload=5.0),
    Variant("dist_x5", "τ_f, τ_d ×5", {"disturbance": 5.0}),
    Variant("limits_50", "50 % of the torque limits", {"tau_fraction": 0.5}),
    Variant("filter_20", "estimator: difference at 20 Hz", cutoff=20.0),
    Variant("filter_200", "estimator: difference at 200 Hz", cutoff=200.0),
    Variant("horizon_20", "20 s horizon", horizon=20.0),
)


@dataclasses.dataclass(frozen=True)
class Config:
    """A configuration validated: a label, a controller's name and its trial's values.

    Attributes
    ----------
    key : str
        Identifier, e.g. ``"AFoFxNTSM/smooth"``.
    name : str
        The controller.
    params : dict
        Its trial's values (:func:`fosmc.experiments.drive.space.build`); empty for
        a reference row, whose controller and estimator are ``ctrl`` and ``est``.
    ctrl, est : object, optional
        A reference row's controller and estimator.
    """

    key: str
    name: str
    params: dict
    ctrl: Any = None
    est: Any = None

    def parts(self, control_dt: float) -> tuple[Any, Any]:
        """The controller and the estimator at this control period.

        Parameters
        ----------
        control_dt : float
            The control period, s.

        Returns
        -------
        (Controller, estimator)
        """
        if self.ctrl is not None:
            return self.ctrl, self.est
        return sp.build(self.name, self.params, control_dt)


def baselines() -> list[Config]:
    """The realism study's reference rows, with its 50 Hz filtered difference.

    Returns
    -------
    list of Config
    """
    est = estimators.FilteredDifference(cd.VELOCITY_CUTOFF)
    return [
        Config("AFoFxNTSM/paper", "AFoFxNTSM", {}, control.AFoFxNTSM.paper(), est),
        Config(
            "ATDENTSM/paper-tde20",
            "ATDENTSM",
            {},
            control.ATDENTSM.paper().replace(tde_cutoff=TDE_CUTOFF),
            est,
        ),
    ]


def validate(
    configs: list[Config],
    st: DriveSettings,
    *,
    seeds: int = SEEDS,
    variants: tuple[Variant, ...] = VARIANTS,
    threads: int | None = None,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Run every configuration under every variant on ``seeds`` fresh seeds.

    Parameters
    ----------
    configs : list of Config
        The configurations.
    st : DriveSettings
        The search's settings (its condition, horizon, step and seed).
    seeds : int
        Fresh seeds, >= 1.
    variants : tuple of Variant
        The conditions.
    threads : int, optional
        Threads of the batch engine (default: every core).
    progress : callable, optional
        Called as ``progress(done, total)`` after each variant.

    Returns
    -------
    list of dict
        Per (configuration, variant): ``config``, ``name``, ``variant`` and the
        :func:`~fosmc.experiments.drive.trial.score` of its seeds.
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds must be an integer >= 1, got {seeds!r}")
    fresh = seeds_of(st.seed, seeds, offset=1)
    base = cd.condition(st.condition)
    threads = (os.cpu_count() or 1) if threads is None else threads
    out: list[dict[str, Any]] = []
    for i, v in enumerate(variants):
        cond = dataclasses.replace(base, **v.changes)
        batch = []
        for c in configs:
            ctrl, est = c.parts(cond.control_dt)
            if v.cutoff is not None:
                est = estimators.FilteredDifference(v.cutoff)
            sv = st if v.horizon is None else dataclasses.replace(st, horizon=v.horizon)
            batch += runs_of(ctrl, est, sv, fresh, cond, payload=v.payload)
        scored = simulate_trials(batch, seeds, st.t_w, threads)
        out += [
            {"config": c.key, "name": c.name, "variant": v.key, **m}
            for c, m in zip(configs, scored, strict=True)
        ]
        if progress is not None:
            progress(i + 1, len(variants))
    return out
