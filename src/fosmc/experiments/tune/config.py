"""Tune files: the ``[tune]`` section, checked here, and the gains files ``fosmc tune`` writes.

A tune file has the sweep's sections (checked by the sweep's schema) but
``[sweep]``, and none of the keys of the Monte Carlo draws
(``robot.perturbation``, ``scenario.disturbance_scale``,
``scenario.uncertainty_scale``, ``scenario.initial_error``): each trial runs
the nominal plant. ``[tune]`` has ``trials``, ``weights``, ``study`` and ``seed``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ... import control
from ..sweep.checks import ConfigError, check_gains, describe, is_real, read_toml
from ..sweep.config import Sweep
from ..sweep.toml_file import SECTIONS, check_sections, from_dict

__all__ = ["TUNE_KEYS", "WEIGHTS", "gains_from_toml", "read_config"]

WEIGHTS = ("rms", "chattering", "effort")
TUNE_KEYS = frozenset({"trials", "weights", "study", "seed"})
_SWEEP_ONLY = ("does not apply to fosmc tune: each trial runs the nominal plant of the case (no "
               "perturbation, scaling or initial offset; the Monte Carlo belongs to fosmc sweep) "
               "and [tune] has its own seed; remove it")  # fmt: skip
_REFUSED = {
    key: _SWEEP_ONLY
    for key in (
        "sweep",
        "robot.perturbation",
        "scenario.disturbance_scale",
        "scenario.uncertainty_scale",
        "scenario.initial_error",
    )
}


def read_config(data: dict, src: str) -> tuple[Sweep, dict]:
    """A tune file's configuration and its checked ``[tune]`` section.

    The file has the sweep's sections but ``[sweep]``, with ``[tune]`` and
    without the keys of the Monte Carlo draws; the sweep's schema checks the
    rest.

    Parameters
    ----------
    data : dict
        The parsed file.
    src : str
        Its name, for messages.

    Returns
    -------
    sw : Sweep
        The configuration (its axes are the search space).
    options : dict
        ``trials``, ``weights``, ``study`` and ``seed``.

    Raises
    ------
    ConfigError
        Naming the file, the key path and the reason.
    """
    check_sections(data, src, {**SECTIONS, "tune": TUNE_KEYS}, _REFUSED)
    sw = from_dict({k: v for k, v in data.items() if k != "tune"}, src, refused=_REFUSED)
    return sw, _tune_options(data, src)


def _tune_options(data: dict, src: str) -> dict:
    """The checked ``[tune]`` section."""
    t = data.get("tune", {})
    w = t.get("weights", {})
    if not isinstance(w, dict):
        raise ConfigError(src, "tune.weights", "must be a table, e.g. { rms = 1.0 }")
    for k, v in w.items():
        if k not in WEIGHTS:
            raise ConfigError(src, f"tune.weights.{k}",
                              f"unknown weight; valid are {', '.join(WEIGHTS)}")  # fmt: skip
        if not is_real(v) or not math.isfinite(v) or v < 0:
            raise ConfigError(src, f"tune.weights.{k}",
                              f"must be a finite number >= 0, got {describe(v)}")  # fmt: skip
    weights = {"rms": 1.0, "chattering": 0.0, "effort": 0.0} | {k: float(v) for k, v in w.items()}
    if not any(v > 0 for v in weights.values()):
        raise ConfigError(src, "tune.weights", "every weight is 0, so every trial would score 0: "
                          "give at least one weight > 0")  # fmt: skip
    trials = t.get("trials", 30)
    if not isinstance(trials, int) or isinstance(trials, bool) or trials < 1:
        raise ConfigError(src, "tune.trials", f"must be an integer >= 1, got {describe(trials)}")
    study = t.get("study", "fosmc")
    if not isinstance(study, str) or not study:
        raise ConfigError(src, "tune.study", f"must be a non-empty string, got {describe(study)}")
    seed = t.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**31:
        raise ConfigError(src, "tune.seed", f"must be an integer in [0, 2**31), got "
                          f"{describe(seed)}")  # fmt: skip
    return {"trials": trials, "weights": weights, "study": study, "seed": seed}


def gains_from_toml(path: str | Path) -> tuple[str, dict[str, Any]]:
    """Read a gains file: ``[controller]`` ``name`` and ``[controller.gains]``.

    This is the layout of the ``best_gains.toml`` that :func:`tune` writes.

    Nothing else may be in the file. Each gain must be one of the
    controller's, of the type of its ``.paper()`` value (a number is never a
    boolean or a string) and in its range.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    name, gains
        The controller's name and its gains (numbers as floats).

    Raises
    ------
    ConfigError
        Naming the file, the key path (``controller.gains.delta4``) and the
        expected type or range.
    """
    path = Path(path)
    src = str(path)
    data = read_toml(path)
    for sec in data:
        if sec != "controller":
            raise ConfigError(src, sec, "unknown section; a gains file has only [controller] "
                              "(with name) and [controller.gains]")  # fmt: skip
    ctrl = data.get("controller")
    if not isinstance(ctrl, dict):
        raise ConfigError(src, "controller", "missing (required): [controller] with name = "
                          "\"...\" and [controller.gains]")  # fmt: skip
    for k in ctrl:
        if k not in ("name", "gains"):
            raise ConfigError(src, f"controller.{k}", "unknown key; valid keys are gains, name")
    if "name" not in ctrl:
        raise ConfigError(src, "controller.name", "missing (required)")
    name = ctrl["name"]
    if not isinstance(name, str) or name not in control.available():
        raise ConfigError(src, "controller.name", f"unknown controller {name!r}; available: "
                          f"{', '.join(control.available())}")  # fmt: skip
    return name, check_gains(src, "controller.gains", name, ctrl.get("gains", {}))
