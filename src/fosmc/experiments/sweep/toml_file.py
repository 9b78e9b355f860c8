"""Sweep files: their TOML sections and keys, read into a :class:`~fosmc.experiments.sweep.Sweep`.

Unknown sections and keys are errors naming the file and the key path; the
values are checked by :class:`Sweep` itself. A section that another command
reads (``[tune]``) is refused with the command it belongs to; that command
checks its own keys and refuses the ones it has no use for, through
:func:`check_sections`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .checks import ConfigError, describe, is_real, read_toml
from .config import Sweep

__all__ = ["FOREIGN", "SECTIONS", "check_sections", "from_config", "from_dict", "load_sweep"]

SECTIONS: dict[str, frozenset[str] | None] = {
    "sweep": frozenset({"runs", "seed", "metrics", "engine"}),
    "controller": frozenset({"name", "gains"}),
    "robot": frozenset({"name", "perturbation", "viscous", "coulomb"}),
    "scenario": frozenset(
        {
            "name",
            "case",
            "horizon",
            "dt",
            "control_dt",
            "disturbance_scale",
            "uncertainty_scale",
            "initial_error",
            "q_bound",
        }
    ),
    "axes": None,  # any gain of the controller
}
# a section another command reads: named in the error, its keys are that command's business
FOREIGN = {"tune": "applies to fosmc tune only; remove it from a sweep file"}


def check_sections(data: Mapping, source: str, sections: Mapping[str, frozenset[str] | None],
                   refused: Mapping[str, str]) -> None:  # fmt: skip
    """Refuse unknown sections and keys, and the refused ones with their reason.

    Parameters
    ----------
    data : mapping
        The parsed file.
    source : str
        Its name, for messages.
    sections : mapping
        Section -> its keys (None: any key).
    refused : mapping
        ``"section"`` or ``"section.key"`` -> why it does not apply here.

    Raises
    ------
    ConfigError
        At the first unknown or refused section or key.
    """
    for sec, val in data.items():
        if sec in refused:
            raise ConfigError(source, sec, refused[sec])
        if sec not in sections:
            valid = ", ".join(s for s in sections if s not in refused)
            raise ConfigError(source, sec, f"unknown section; valid sections are {valid}")
        if not isinstance(val, dict):
            raise ConfigError(source, sec, f"must be a table, got {describe(val)}")
        allowed = sections[sec]
        if allowed is None:
            continue
        for k in val:
            if f"{sec}.{k}" in refused:
                raise ConfigError(source, f"{sec}.{k}", refused[f"{sec}.{k}"])
            if k not in allowed:
                valid = ", ".join(sorted(a for a in allowed if f"{sec}.{a}" not in refused))
                raise ConfigError(source, f"{sec}.{k}", f"unknown key; valid keys are {valid}")


def _range(src: str, key: str, v: object) -> tuple[Any, Any]:
    if is_real(v):
        return (float(v), float(v))  # type: ignore[arg-type]
    if isinstance(v, list) and len(v) == 2:
        return (v[0], v[1])
    raise ConfigError(src, key, f"must be a number or [low, high], got {describe(v)}")


def _axes(source: str, axes: dict) -> tuple[dict, dict]:
    grid, rand = {}, {}
    for k, v in axes.items():
        if isinstance(v, list):
            grid[k] = v
        elif isinstance(v, dict):
            extra = set(v) - {"low", "high", "log"}
            if extra or "low" not in v or "high" not in v:
                msg = "a random axis is { low = …, high = …, log = true|false }"
                raise ConfigError(source, f"axes.{k}", msg)
            rand[k] = (v["low"], v["high"], v.get("log", False))
        else:
            raise ConfigError(source, f"axes.{k}", f"must be a list (grid) or a table (random), "
                              f"got {describe(v)}")  # fmt: skip
    return grid, rand


def from_dict(data: dict, source: str = "<dict>", *,
              refused: Mapping[str, str] | None = None) -> Sweep:  # fmt: skip
    """Build a Sweep from the parsed TOML structure; unknown keys are errors.

    Parameters
    ----------
    data : dict
        The parsed file.
    source : str
        Its name, for messages.
    refused : mapping, optional
        Sections or keys (``"section.key"``) to refuse, with the reason;
        default :data:`FOREIGN` (another command's sections).

    Returns
    -------
    Sweep
        The validated sweep.

    Raises
    ------
    ConfigError
        Naming the file, the key path and the reason.
    """
    check_sections(data, source, SECTIONS, FOREIGN if refused is None else refused)
    ctrl = data.get("controller", {})
    if "name" not in ctrl:
        raise ConfigError(source, "controller.name", "missing (required)")
    if not isinstance(ctrl.get("gains", {}), dict):
        raise ConfigError(source, "controller.gains", "must be a table of gain = value")
    grid, rand = _axes(source, data.get("axes", {}))
    sw, rb, sc = data.get("sweep", {}), data.get("robot", {}), data.get("scenario", {})
    kw: dict[str, Any] = {
        "controller": ctrl["name"], "gains": dict(ctrl.get("gains", {})), "grid": grid,
        "random": rand, "source": source,
    }  # fmt: skip
    for key in ("runs", "seed", "engine"):
        if key in sw:
            kw[key] = sw[key]
    if "metrics" in sw:
        if not isinstance(sw["metrics"], list):
            raise ConfigError(source, "sweep.metrics", "must be a list of metric names")
        kw["metrics"] = tuple(sw["metrics"])
    if "name" in rb:
        kw["robot"] = rb["name"]
    if "perturbation" in rb:
        kw["perturbation"] = rb["perturbation"]
    for key in ("viscous", "coulomb"):
        if key in rb:
            kw[key] = tuple(rb[key]) if isinstance(rb[key], list) else rb[key]
    if "name" in sc:
        kw["scenario"] = sc["name"]
    for key in ("case", "horizon", "dt", "control_dt", "initial_error", "q_bound"):
        if key in sc:
            kw[key] = sc[key]
    for key in ("disturbance_scale", "uncertainty_scale"):
        if key in sc:
            kw[key] = _range(source, f"scenario.{key}", sc[key])
    try:
        return Sweep(**kw)
    except TypeError as exc:  # pragma: no cover - keys are checked above
        raise ConfigError(source, "<file>", str(exc)) from None


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a TOML sweep file.

    Parameters
    ----------
    path : path
        The file.

    Returns
    -------
    Sweep
        The validated sweep.

    Raises
    ------
    ConfigError
        Naming the file, the key path and the reason.
    """
    path = Path(path)
    return from_dict(read_toml(path), str(path))


def from_config(cfg: dict, source: str) -> Sweep:
    """The Sweep of a resolved description (the ``config`` of a folder's ``sweep.json``).

    Parameters
    ----------
    cfg : dict
        Every field of a :class:`Sweep` but ``source``, as JSON data.
    source : str
        Where it was read, for messages.

    Returns
    -------
    Sweep
        The validated sweep.

    Raises
    ------
    ConfigError
        If ``cfg`` is not a description of this fosmc version.
    """
    kw = dict(cfg)
    for k in ("viscous", "coulomb", "disturbance_scale", "uncertainty_scale", "metrics"):
        if k in kw and isinstance(kw[k], list):
            kw[k] = tuple(kw[k])
    if isinstance(kw.get("random"), dict):
        kw["random"] = {k: tuple(v) if isinstance(v, list) else v for k, v in kw["random"].items()}
    names = {f.name for f in dataclasses.fields(Sweep)} - {"source"}
    if set(kw) - names or "controller" not in kw:
        raise ConfigError(source, "config", "not a sweep description of this fosmc version")
    return Sweep(**kw, source=source)
