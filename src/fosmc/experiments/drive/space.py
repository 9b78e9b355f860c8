"""The search space on the real drive: every controller's gains, its remedy and its estimator.

Issue 25's fronts search, for each compared controller, the law's gains (the
boxes of the ideal arm's fair search, :data:`fosmc.experiments.paper.fair.SPACES`,
for the paper's three laws), its chattering remedy, and the drive's joint-state
estimator, on equal terms:

- **remedy**: the boundary layer φ of FoFxNTSM and AFoFxNTSM (sign(s) replaced
  by sat(s/φ); the lower end of its log box stands for φ = 0, the paper's law),
  ATDENTSM's own φ (already one of its gains) and its filtered TDE
  (``tde_cutoff``, Hz; the upper end is no filter at the 1 kHz rate's Nyquist
  frequency); the super-twisting algorithm is itself the remedy of a first-order
  sliding mode; computed torque with PD has no switching term;
- **estimator** (:data:`ESTIMATORS`): a categorical choice of the filtered
  difference (its cutoff searched), Levant's differentiator (its L searched) and a
  Kalman filter per joint (its jerk density S searched; R is the variance the
  drive's encoder and noise give, r²/12 + σ², as a practitioner measures it).
  Every trial samples the three estimators' parameters, so that the space is
  the same in every trial (NSGA-II's crossover needs it); only the chosen
  estimator's is read.

:func:`build` maps a trial's values to (controller, estimator); :func:`start_params`
gives the enqueued first trial of each study: the controller's start gains of
the ideal arm's search (its ``.paper()`` gains; ATDENTSM's frozen start) with
the realism study's estimator, a 50 Hz filtered difference.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ... import control
from ...sim import estimators
from ..paper import fair
from ..paper.fair import Param
from ..realism.conditions import NOISE, VELOCITY_CUTOFF
from ..realism.sources import encoder_resolution

__all__ = [
    "CONTROLLERS",
    "ESTIMATORS",
    "EST_SPACE",
    "GAIN_SPACES",
    "build",
    "estimator",
    "space",
    "start_params",
]

# Every controller compared on the real drive: the paper's method first.
CONTROLLERS = ("AFoFxNTSM", "FoFxNTSM", "ATDENTSM", "STA", "ComputedTorquePD")
ESTIMATORS = ("difference", "levant", "kalman")

_PHI = Param(1e-7, 10.0, True, (True, False))  # the lower end stands for φ = 0 (sign)
GAIN_SPACES: dict[str, dict[str, Param]] = {
    "AFoFxNTSM": {**fair.SPACES["AFoFxNTSM"], "phi": _PHI},
    "FoFxNTSM": {**fair.SPACES["FoFxNTSM"], "phi": _PHI},
    # 1 kHz control: 500 Hz is the Nyquist frequency, a filter there passes all it can see
    "ATDENTSM": {**fair.SPACES["ATDENTSM"], "tde_cutoff": Param(0.5, 500.0, True, (False, True))},
    # λ of the surface, k1 and k2 of the super-twisting terms (Levant 1993), five to eight
    # decades around the default of STA.paper() (λ = 10, k1 = 10.6, k2 = 214)
    "STA": {"lam": Param(0.1, 1e3), "k1": Param(1e-2, 1e4), "k2": Param(1e-2, 1e6)},
    # the PD of computed torque: ω_n² and 2ζω_n, from 1 rad/s to 1e3 rad/s bandwidth
    "ComputedTorquePD": {"kp": Param(1.0, 1e6), "kd": Param(0.1, 1e4)},
}
# The estimators' parameters: the filtered difference's cutoff (Hz; 500 Hz is the raw
# difference's Nyquist frequency at 1 kHz), Levant's L (rad/s³, a bound on |q⁽³⁾|) and the
# Kalman filter's jerk density S (rad²/s⁵)
EST_SPACE: dict[str, Param] = {
    "est_cutoff": Param(1.0, 500.0, True, (False, True)),
    "est_lipschitz": Param(1.0, 1e6),
    "est_process": Param(1e-2, 1e10),
}
_EST_KEY = {"difference": "est_cutoff", "levant": "est_lipschitz", "kalman": "est_process"}
_CTPD_START = {"kp": 400.0, "kd": 40.0}


def space(name: str) -> dict[str, Param]:
    """Every float parameter of ``name``'s trials: its gains, then the estimators'.

    Parameters
    ----------
    name : str
        A controller of :data:`CONTROLLERS`.

    Returns
    -------
    dict
        Parameter name -> its box (the categorical ``"estimator"`` is apart).
    """
    if name not in GAIN_SPACES:
        raise ValueError(
            f"no real-drive search space for {name!r}; valid are {', '.join(CONTROLLERS)}"
        )
    return {**GAIN_SPACES[name], **EST_SPACE}


def estimator(
    params: dict[str, Any],
    control_dt: float = 1e-3,
    *,
    resolution: Any = None,
    noise: float = NOISE,
) -> Any:
    """The drive's estimator of a trial's ``"estimator"`` and its parameter.

    Parameters
    ----------
    params : dict
        A trial's values; ``"estimator"`` is one of :data:`ESTIMATORS`.
    control_dt : float
        The control period, s: a filtered difference's cutoff is clipped below
        Nyquist (``0.5 / control_dt``), where it is the raw difference.
    resolution : float or array, optional
        The encoders' resolution, rad (default the PUMA 560's), and
    noise : float
        the position noise's σ, rad: the Kalman filter's R = r²/12 + σ².

    Returns
    -------
    FilteredDifference, LevantDifferentiator or KalmanJoint
    """
    kind = params.get("estimator")
    if kind not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {ESTIMATORS}, got {kind!r}")
    value = float(params[_EST_KEY[kind]])
    if kind == "difference":
        return estimators.FilteredDifference(value if value < 0.5 / control_dt else math.inf)
    if kind == "levant":
        return estimators.LevantDifferentiator(value)
    res = encoder_resolution() if resolution is None else np.asarray(resolution, dtype=float)
    r = np.atleast_1d(res**2 / 12.0 + float(noise) ** 2)
    return estimators.KalmanJoint(value, measurement=tuple(float(x) for x in r))


def build(
    name: str, params: dict[str, Any], control_dt: float = 1e-3
) -> tuple[control.Controller, Any]:
    """The controller and the estimator of one trial's values.

    Parameters
    ----------
    name : str
        A controller of :data:`CONTROLLERS`.
    params : dict
        The trial's values: the keys of :func:`space` and ``"estimator"``.
    control_dt : float
        The control period, s (for :func:`estimator`).

    Returns
    -------
    (Controller, estimator)
        The remedy's parameter at the lower end of its box means none (φ = 0),
        at the upper end of ATDENTSM's ``tde_cutoff`` no filter (inf).
    """
    box = space(name)
    gains = {k: float(v) for k, v in params.items() if k in GAIN_SPACES[name]}
    missing = set(GAIN_SPACES[name]) - set(gains)
    if missing:
        raise ValueError(f"missing gains for {name}: {', '.join(sorted(missing))}")
    unknown = set(params) - set(box) - {"estimator"}
    if unknown:
        raise ValueError(f"unknown parameters for {name}: {', '.join(sorted(unknown))}")
    if "phi" in gains and name != "ATDENTSM" and gains["phi"] <= box["phi"].lo:
        gains["phi"] = 0.0
    if name == "ATDENTSM" and gains["tde_cutoff"] >= box["tde_cutoff"].hi:
        gains["tde_cutoff"] = math.inf
    if name in fair.SPACES:
        tde = gains.pop("tde_cutoff", None)
        phi = gains.pop("phi") if name != "ATDENTSM" else None
        ctrl = fair.build_controller(name, gains)
        extra = {k: v for k, v in (("tde_cutoff", tde), ("phi", phi)) if v is not None}
        ctrl = ctrl.replace(**extra) if extra else ctrl
    else:
        ctrl = control.get(name)(**gains)
    return ctrl, estimator(params, control_dt)


def start_params(name: str) -> dict[str, Any]:
    """The first, enqueued trial of ``name``'s study: its start gains, the realism estimator.

    Parameters
    ----------
    name : str
        A controller of :data:`CONTROLLERS`.

    Returns
    -------
    dict
        The ideal arm's start gains (:func:`fosmc.experiments.paper.fair.paper_params`;
        STA's ``.paper()``, computed torque's kp = 400, kd = 40), φ at its lower end
        (none; ATDENTSM keeps its own), no TDE filter, and the 50 Hz filtered
        difference of ``fosmc realism``, clipped into the boxes.
    """
    box = space(name)
    if name in fair.SPACES:
        g: dict[str, Any] = dict(fair.paper_params(name))
    elif name == "STA":
        c = control.STA.paper()
        g = {"lam": c.lam, "k1": c.k1, "k2": c.k2}
    else:
        g = dict(_CTPD_START)
    if name in ("AFoFxNTSM", "FoFxNTSM"):
        g["phi"] = box["phi"].lo
    if name == "ATDENTSM":
        g["tde_cutoff"] = box["tde_cutoff"].hi
    g |= {"est_cutoff": VELOCITY_CUTOFF, "est_lipschitz": 1e3, "est_process": 1e4}
    out = {k: float(np.clip(v, box[k].lo, box[k].hi)) for k, v in g.items()}
    return out | {"estimator": "difference"}
