"""Sweeps and Monte Carlo runs: a TOML (or Python) description, a plan, and its execution.

A sweep is the cartesian product of its *grid* axes, each point repeated
``runs`` times with fresh random draws: of its *random* axes, of the robot's
parameter perturbation, of the disturbance scaling and of the initial error.
Every run has its own seed, derived from the sweep's seed and the run's index,
so that a run gives the same result wherever and whenever it is executed.

Execution is local (a process pool over all cores) or on a Dask cluster
(``scheduler="local"`` starts a LocalCluster, ``"tcp://host:port"`` connects
to one). Each finished run is written at once, atomically, as one JSON file
under ``out/runs/``; a rerun skips the runs already there, so an interrupted
sweep resumes with the same command. The tidy table ``out/results.parquet``
(CSV without pyarrow) is assembled from those files at the end.

What keeps runs from being lost or mixed:

- ``out/sweep.json`` holds the resolved description and its fingerprint (a
  SHA-256 of it). A rerun into the same folder with a different description
  is refused, with the keys that differ; ``restart=True`` (``--restart``)
  discards the old runs instead.
- ``out/.fosmc.lock`` is held (``flock``) while a sweep runs: a second sweep
  into the same folder is refused at once.
- Each run file holds the hash of its run's spec (the fingerprint, the seed,
  the draws) and a checksum of its content. A stray, truncated, edited or
  foreign file is named in a :class:`SweepWarning` and never counted; a run
  whose file is bad is run again.
- A run whose trace or file cannot be written is not committed at all, so
  that a rerun does it again; the sweep then ends with
  :class:`SweepIncomplete`.
- Pool workers ignore Ctrl-C (the parent stops them at once) and die with
  their parent, however it dies.

TOML layout (every key optional unless marked)::

    [sweep]
    runs = 10            # repetitions per grid point
    seed = 0
    metrics = ["rms", "peak_torque", "chattering", "control_effort", "settling_time"]

    [controller]
    name = "AFoFxNTSM"   # required, a registered controller
    gains = { delta4 = 40.0 }          # base gains over .paper()

    [robot]
    name = "Puma560"     # or "Puma560Corke", or a URDF: a path, "ur5", "panda", "puma560"
    perturbation = 0.2   # each inertial and gravity constant scaled by U(1-p, 1+p)
    viscous = [0.0, 0.0, 0.0]          # joint friction of the true plant
    coulomb = [0.0, 0.0, 0.0]

    [scenario]
    case = 2
    horizon = 10.0       # an integer multiple of dt
    dt = 1e-4
    control_dt = 1e-3
    disturbance_scale = [0.5, 1.5]     # a number, or a [low, high] uniform range
    uncertainty_scale = 1.0
    initial_error = 0.05               # q(0) = paper q(0) + U(-e, e) per joint, rad
    q_bound = 10.0

    [axes]               # over any gain of the controller
    alpha = [0.5, 0.7, 0.9]                         # grid
    delta4 = { low = 10.0, high = 100.0, log = true }   # random; log is true or false

A gain's value has the type of its ``.paper()`` value: a number (never a
boolean or a string), a string, or an array of numbers. A robot with other
than 3 joints tracks a joint sinusoid, so ``scenario.case`` and the
disturbance, uncertainty and initial-error keys do not apply to it and are
refused. ``fosmc tune`` reads the same layout with a ``[tune]`` section, and
refuses the keys that only a Monte Carlo uses (see :mod:`fosmc.experiments.tune`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import numbers
import os
import re
import signal
import sys
import threading
import time
import tomllib
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import control, metrics, robots, scenarios
from ..sim import SimulationDiverged, simulate
from ._io import atomic_save_path, atomic_write, atomic_write_text, folder_lock

__all__ = [
    "ConfigChangedError",
    "ConfigError",
    "MissingExtraError",
    "RunSpec",
    "Sweep",
    "SweepIncomplete",
    "SweepWarning",
    "fingerprint",
    "load_sweep",
    "read_rows",
    "run_one",
    "run_sweep",
    "summarize",
]

METRICS = ("rms", "peak_torque", "chattering", "control_effort", "settling_time", "iae")
ROBOTS = ("Puma560", "Puma560Corke")
RUN_FORMAT = 2  # version of the run files' layout
PLAN_BYTES_PER_RUN = 4096  # one run's spec, hash and row in memory (measured: about 3 KB)
_RUN_NAME = re.compile(r"run-(\d{6,})\.json")


class ConfigError(ValueError):
    """A sweep description is invalid; the message names the file, the key and the reason."""

    def __init__(self, source: str, key: str, reason: str):
        self.source, self.key, self.reason = source, key, reason
        super().__init__(f"{source}: {key}: {reason}")


class ConfigChangedError(ValueError):
    """An output folder holds the work of another configuration."""


class MissingExtraError(RuntimeError):
    """An optional dependency is not installed; the message names the extra to install."""


class SweepIncomplete(RuntimeError):
    """Some runs could not be saved; the others are, and a rerun does the missing ones."""


class SweepWarning(UserWarning):
    """A file in a sweep folder is not a run of this sweep, or is damaged; it is not counted."""


def require(module: str, extra: str, what: str) -> Any:
    """Import ``module``, or raise :class:`MissingExtraError` naming ``fosmc[extra]``."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{what} needs the optional dependency {exc.name or module!r}: "
            f"pip install 'fosmc[{extra}]'"
        ) from None


# --- the description -----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Sweep:
    """A validated sweep; build it with :func:`load_sweep` or directly in Python.

    Parameters
    ----------
    controller : str
        A registered controller name.
    gains : dict
        Base gains over ``.paper()``.
    grid : dict of str to list
        Grid axes: gain name -> values.
    random : dict of str to (low, high, log)
        Random axes: gain name -> uniform (or log-uniform) range.
    runs : int
        Repetitions per grid point.
    seed : int
        Seed of the whole sweep.
    robot : str
        ``"Puma560"`` (AKB), ``"Puma560Corke"`` (3-DOF DH), or a URDF: a path, or
        one of the examples ``"puma560"``, ``"ur5"``, ``"panda"``. A robot with
        other than 3 joints tracks ``scenarios.joint_sinusoid`` (``case`` and the
        disturbance keys then do not apply, and must keep their defaults).
    perturbation : float
        Relative spread p, in [0, 1): each AKB inertial and gravity constant (or,
        for the Corke model, each link's mass and inertia) and each joint's
        friction is scaled by its own factor drawn from U(1 - p, 1 + p).
    viscous, coulomb : tuple of float
        Friction of the true plant.
    case : int
        The paper's scenario, 1 or 2.
    horizon, dt, control_dt : float
        Simulation settings, s; the horizon is an integer multiple of ``dt``.
    disturbance_scale, uncertainty_scale : (float, float)
        Uniform ranges of the scaling of τ_d and τ_f.
    initial_error : float
        Half-width of the uniform initial offset added to the paper's q(0), rad.
    q_bound : float
        Divergence threshold on |q - q_d|, rad.
    metrics : tuple of str
        Metrics kept per run (see ``METRICS``).
    source : str
        Where the description came from (for messages).

    Raises
    ------
    ConfigError
        If a value has the wrong type or range, a gain is unknown, or the
        sweep's arrays could not fit in memory (the message gives the bytes).
        Numbers are stored as floats (``50`` and ``50.0`` are one sweep).
    """

    controller: str
    gains: dict = dataclasses.field(default_factory=dict)
    grid: dict = dataclasses.field(default_factory=dict)
    random: dict = dataclasses.field(default_factory=dict)
    runs: int = 1
    seed: int = 0
    robot: str = "Puma560"
    perturbation: float = 0.0
    viscous: tuple = ()
    coulomb: tuple = ()
    case: int = 2
    horizon: float = 10.0
    dt: float = 1e-4
    control_dt: float = 1e-3
    disturbance_scale: tuple = (1.0, 1.0)
    uncertainty_scale: tuple = (1.0, 1.0)
    initial_error: float = 0.0
    q_bound: float = 10.0
    metrics: tuple = ("rms", "peak_torque", "chattering", "control_effort", "settling_time")
    source: str = "<python>"

    def __post_init__(self) -> None:
        for name, value in validate(self).items():
            object.__setattr__(self, name, value)

    @property
    def n_runs(self) -> int:
        """Total number of runs."""
        return math.prod(len(v) for v in self.grid.values()) * self.runs

    def plan(self) -> list[RunSpec]:
        """Every run of the sweep, in index order (deterministic)."""
        keys = list(self.grid)
        points = [dict(zip(keys, combo, strict=True))
                  for combo in _product([self.grid[k] for k in keys])]  # fmt: skip
        root = np.random.SeedSequence(self.seed)
        children = root.spawn(self.n_runs)
        specs = []
        idx = 0
        for point in points:
            for _ in range(self.runs):
                rng = np.random.default_rng(children[idx])
                gains = dict(self.gains) | point
                for k, (lo, hi, log) in self.random.items():
                    u = rng.uniform(math.log(lo), math.log(hi)) if log else rng.uniform(lo, hi)
                    gains[k] = float(math.exp(u)) if log else float(u)
                p = self.perturbation
                specs.append(RunSpec(
                    index=idx,
                    seed=int(children[idx].generate_state(1)[0]),
                    gains=gains,
                    inertia_scale=rng.uniform(1 - p, 1 + p, 23).tolist(),
                    motor_scale=rng.uniform(1 - p, 1 + p, 3).tolist(),
                    gravity_scale=rng.uniform(1 - p, 1 + p, 5).tolist(),
                    disturbance_scale=float(rng.uniform(*self.disturbance_scale)),
                    uncertainty_scale=float(rng.uniform(*self.uncertainty_scale)),
                    q0_offset=rng.uniform(-self.initial_error, self.initial_error, 3).tolist(),
                ))  # fmt: skip
                idx += 1
        return specs


def _product(lists: Sequence[Sequence]) -> Iterable[tuple]:
    if not lists:
        yield ()
        return
    for head in lists[0]:
        for tail in _product(lists[1:]):
            yield (head, *tail)


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run (JSON-serialisable)."""

    index: int
    seed: int
    gains: dict
    inertia_scale: list
    motor_scale: list
    gravity_scale: list
    disturbance_scale: float
    uncertainty_scale: float
    q0_offset: list


# --- checks --------------------------------------------------------------------------------
def _is_real(v: object) -> bool:
    """A real number that is not a boolean (TOML's true/false are not numbers)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def describe(v: object) -> str:
    """A value and its TOML type, for messages: ``true (a boolean)``."""
    if isinstance(v, bool | np.bool_):
        return f"{str(bool(v)).lower()} (a boolean)"
    if isinstance(v, str):
        return f"{v!r} (a string)"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list | tuple):
        return f"{list(v)!r} (an array)"
    if isinstance(v, numbers.Integral):
        return f"{v!r} (an integer)"
    if isinstance(v, numbers.Real):
        return f"{v!r} (a number)"
    return f"{v!r} (of type {type(v).__name__})"


def _gain_kinds(cls: type) -> dict[str, str]:
    """Each gain's kind, from its ``.paper()`` value: "number", "string" or "array"."""
    paper = cls.paper()
    kinds = {}
    for f in dataclasses.fields(cls):
        v = getattr(paper, f.name)
        kinds[f.name] = ("string" if isinstance(v, str) else "array" if isinstance(v, tuple | list)
                         else "boolean" if isinstance(v, bool) else "number")  # fmt: skip
    return kinds


_EXPECTED = {"number": "a number", "string": "a string", "array": "an array of numbers",
             "boolean": "true or false"}  # fmt: skip


def _gain_value(src: str, key: str, kind: str, value: object) -> Any:
    """``value`` checked to be of ``kind`` and normalised (numbers as float, arrays as tuple)."""
    ok = {
        "number": _is_real(value),
        "string": isinstance(value, str),
        "boolean": isinstance(value, bool),
        "array": isinstance(value, list | tuple) and len(value) > 0
        and all(_is_real(x) for x in value),
    }[kind]  # fmt: skip
    if not ok:
        raise ConfigError(src, key, f"expected {_EXPECTED[kind]}, got {describe(value)}")
    if kind == "number":
        return float(value)  # type: ignore[arg-type]
    if kind == "array":
        return tuple(float(x) for x in value)  # type: ignore[union-attr]
    return value


def check_gains(src: str, where: str, controller: str, gains: object) -> dict:
    """Check a table of gains for ``controller``; return it normalised.

    Each key must be a gain of the controller, each value of the type of its
    ``.paper()`` value and in its range; errors are :class:`ConfigError`
    naming ``where.<gain>``.
    """
    if not isinstance(gains, dict):
        raise ConfigError(src, where, f"must be a table of gain = value, got {describe(gains)}")
    cls = control.get(controller)
    kinds = _gain_kinds(cls)
    out = {}
    for k, v in gains.items():
        if k not in kinds:
            raise ConfigError(src, f"{where}.{k}", f"{controller} has no gain {k!r}; its gains "
                              f"are {', '.join(sorted(kinds))}")  # fmt: skip
        out[k] = _gain_value(src, f"{where}.{k}", kinds[k], v)
        _try_gains(src, f"{where}.{k}", cls, {k: out[k]})
    _try_gains(src, where, cls, out)
    return out


def _try_gains(src: str, key: str, cls: type, gains: dict) -> None:
    try:
        cls.paper().replace(**gains)
    except (TypeError, ValueError) as exc:
        raise ConfigError(src, key, str(exc)) from None


def _urdf_dof(src: str, name: str) -> int:
    try:
        return _urdf(name).n_dof
    except ImportError as exc:
        raise ConfigError(src, "robot.name", f"a URDF robot needs the optional dependency "
                          f"{exc.name!r}: pip install 'fosmc[urdf]'") from None  # fmt: skip
    except (ValueError, OSError, TypeError) as exc:
        raise ConfigError(src, "robot.name", f"not one of {', '.join(ROBOTS)}, and not a "
                          f"usable URDF: {exc}") from None  # fmt: skip


def _check_sizes(sw: Sweep, n: int, n_steps: int) -> None:
    """Refuse a sweep whose arrays cannot fit in memory, before anything is allocated."""
    from ..sim.simulate import _bytes, _memory_limit

    limit, where = _memory_limit()
    per_run = (n_steps + 1) * (6 * n + 1) * 8  # T, Q, QD, QR, TAU, S and the adaptive state
    if per_run > limit:
        raise ConfigError(sw.source, "scenario.horizon",
                          f"{sw.horizon:g} s at dt = {sw.dt:g} s is {n_steps} steps, whose arrays "
                          f"need {per_run} bytes ({_bytes(per_run)}) per run, more than the "
                          f"{_bytes(limit)} one run may take ({where}); shorten the horizon or "
                          "raise dt")  # fmt: skip
    n_runs = sw.n_runs
    plan = n_runs * PLAN_BYTES_PER_RUN
    if plan > limit:
        points = n_runs // sw.runs
        key = "sweep.runs" if sw.runs * PLAN_BYTES_PER_RUN > limit or points == 1 else "axes"
        raise ConfigError(sw.source, key,
                          f"{sw.runs} runs x {points} grid points = {n_runs} runs, whose plan and "
                          f"table need about {plan} bytes ({_bytes(plan)}), more than the "
                          f"{_bytes(limit)} available ({where}); split the sweep")  # fmt: skip


def validate(sw: Sweep) -> dict[str, Any]:
    """Check a sweep before anything starts; raise ConfigError naming the key.

    Returns the fields whose values are normalised (numbers as floats,
    sequences as tuples), for :class:`Sweep` to store.
    """
    src = sw.source
    if not isinstance(sw.controller, str) or sw.controller not in control.available():
        raise ConfigError(src, "controller.name",
                          f"unknown controller {sw.controller!r}; available: "
                          f"{', '.join(control.available())}")  # fmt: skip
    cls = control.get(sw.controller)
    kinds = _gain_kinds(cls)
    gains = check_gains(src, "controller.gains", sw.controller, sw.gains)
    if not isinstance(sw.grid, dict) or not isinstance(sw.random, dict):
        raise ConfigError(src, "axes", "grid and random must be dicts of gain name to axis")
    for k in {**sw.grid, **sw.random}:
        if k not in kinds:
            raise ConfigError(src, f"axes.{k}", f"{sw.controller} has no gain {k!r}; its gains "
                              f"are {', '.join(sorted(kinds))}")  # fmt: skip
    grid = {}
    for k, vals in sw.grid.items():
        if not isinstance(vals, list | tuple) or not vals:
            raise ConfigError(src, f"axes.{k}", "a grid axis must be a non-empty list")
        grid[k] = [_gain_value(src, f"axes.{k}", kinds[k], v) for v in vals]
        for v in grid[k]:
            _try_gains(src, f"axes.{k}", cls, gains | {k: v})
    rand = {}
    for k, spec in sw.random.items():
        if not isinstance(spec, tuple | list) or len(spec) != 3:
            raise ConfigError(src, f"axes.{k}", "a random axis is (low, high, log)")
        lo, hi, log = spec
        if kinds[k] != "number":
            raise ConfigError(src, f"axes.{k}", f"a random axis needs a numeric gain; {k} is "
                              f"{_EXPECTED[kinds[k]]}")  # fmt: skip
        if not isinstance(log, bool):
            raise ConfigError(src, f"axes.{k}.log", f"expected true or false, got {describe(log)}")
        for name, v in (("low", lo), ("high", hi)):
            if not _is_real(v) or not math.isfinite(v):
                raise ConfigError(src, f"axes.{k}.{name}",
                                  f"expected a finite number, got {describe(v)}")  # fmt: skip
        if not lo < hi:
            raise ConfigError(src, f"axes.{k}", f"need low < high, got low={lo!r}, high={hi!r}")
        if log and lo <= 0:
            raise ConfigError(src, f"axes.{k}", f"a log axis needs low > 0, got {lo!r}")
        _try_gains(src, f"axes.{k}.low", cls, gains | {k: float(lo)})
        _try_gains(src, f"axes.{k}.high", cls, gains | {k: float(hi)})
        rand[k] = (float(lo), float(hi), log)
    _positive_int(src, "sweep.runs", sw.runs)
    if not isinstance(sw.seed, int) or isinstance(sw.seed, bool) or sw.seed < 0:
        raise ConfigError(src, "sweep.seed", f"must be an integer >= 0, got {describe(sw.seed)}")
    if not isinstance(sw.robot, str) or not sw.robot:
        raise ConfigError(src, "robot.name", f"expected a string, got {describe(sw.robot)}")
    _number(src, "robot.perturbation", sw.perturbation, 0.0, 1.0, hi_open=True)
    friction = {}
    for key in ("viscous", "coulomb"):
        v = getattr(sw, key)
        if not isinstance(v, list | tuple) or any(not _is_real(x) or not x >= 0 for x in v):
            raise ConfigError(src, f"robot.{key}", f"must be an array of numbers >= 0, got "
                              f"{describe(v)}")  # fmt: skip
        friction[key] = tuple(float(x) for x in v)
    n = 3 if sw.robot in ROBOTS else _urdf_dof(src, sw.robot)
    for key in ("viscous", "coulomb"):
        if friction[key] and len(friction[key]) != n:
            raise ConfigError(src, f"robot.{key}", f"must have {n} values for this robot, got "
                              f"{len(friction[key])}")  # fmt: skip
    if isinstance(sw.case, bool) or sw.case not in (1, 2) or not isinstance(sw.case, int):
        raise ConfigError(src, "scenario.case", f"must be 1 or 2, got {describe(sw.case)}")
    for key in ("horizon", "dt", "control_dt", "q_bound"):
        _number(src, f"scenario.{key}", getattr(sw, key), 0.0, None, lo_open=True)
    if sw.dt > sw.control_dt:
        raise ConfigError(src, "scenario.dt", f"must not exceed control_dt = {sw.control_dt:g}")
    ratio = sw.control_dt / sw.dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ConfigError(src, "scenario.control_dt", "must be an integer multiple of dt")
    if sw.dt > sw.horizon:
        raise ConfigError(src, "scenario.dt", f"must not exceed the horizon = {sw.horizon:g} s")
    n_steps = round(sw.horizon / sw.dt)
    if not math.isclose(n_steps * sw.dt, sw.horizon, rel_tol=1e-9):
        raise ConfigError(src, "scenario.horizon", f"must be an integer multiple of dt = "
                          f"{sw.dt:g}: {sw.horizon:g} / {sw.dt:g} = "
                          f"{sw.horizon / sw.dt:.10g}")  # fmt: skip
    scales = {}
    for key in ("disturbance_scale", "uncertainty_scale"):
        v = getattr(sw, key)
        if not isinstance(v, list | tuple) or len(v) != 2:
            raise ConfigError(src, f"scenario.{key}", f"must be (low, high), got {describe(v)}")
        lo, hi = v
        _number(src, f"scenario.{key}", lo, 0.0, None)
        _number(src, f"scenario.{key}", hi, lo, None)
        scales[key] = (float(lo), float(hi))
    _number(src, "scenario.initial_error", sw.initial_error, 0.0, None)
    if n != 3:
        defaults = {"case": 2, "disturbance_scale": (1.0, 1.0), "uncertainty_scale": (1.0, 1.0),
                    "initial_error": 0.0}  # fmt: skip
        for key, default in defaults.items():
            if scales.get(key, getattr(sw, key)) != default:
                raise ConfigError(src, f"scenario.{key}",
                                  f"does not apply to robot {sw.robot!r} ({n} joints), which "
                                  "tracks a joint sinusoid without the paper's case; "
                                  "remove it")  # fmt: skip
    if not isinstance(sw.metrics, list | tuple) or not sw.metrics:
        raise ConfigError(src, "sweep.metrics", "must be a non-empty list of metric names")
    for m in sw.metrics:
        if m not in METRICS:
            raise ConfigError(src, "sweep.metrics",
                              f"unknown metric {m!r}; available: {', '.join(METRICS)}")  # fmt: skip
    if not isinstance(sw.source, str):
        raise ConfigError("<python>", "source", f"expected a string, got {describe(sw.source)}")
    _check_sizes(sw, n, n_steps)
    return {
        "gains": gains, "grid": grid, "random": rand, "perturbation": float(sw.perturbation),
        **friction, **scales, "horizon": float(sw.horizon), "dt": float(sw.dt),
        "control_dt": float(sw.control_dt), "initial_error": float(sw.initial_error),
        "q_bound": float(sw.q_bound), "metrics": tuple(sw.metrics),
    }  # fmt: skip


def _positive_int(src, key, v) -> None:
    if not isinstance(v, int) or isinstance(v, bool) or v < 1:
        raise ConfigError(src, key, f"must be an integer >= 1, got {describe(v)}")


def _number(src, key, v, lo, hi, lo_open=False, hi_open=False) -> None:
    if not _is_real(v) or not math.isfinite(v):
        raise ConfigError(src, key, f"must be a finite number, got {describe(v)}")
    if (lo is not None and (v <= lo if lo_open else v < lo)) or (
        hi is not None and (v >= hi if hi_open else v > hi)
    ):
        rng = f"{'(' if lo_open else '['}{lo}, {hi if hi is not None else 'inf'}{')' if hi_open or hi is None else ']'}"  # noqa: E501
        raise ConfigError(src, key, f"must lie in {rng}, got {v!r}")


_SECTIONS = {
    "sweep": {"runs", "seed", "metrics"},
    "controller": {"name", "gains"},
    "robot": {"name", "perturbation", "viscous", "coulomb"},
    "scenario": {
        "case",
        "horizon",
        "dt",
        "control_dt",
        "disturbance_scale",
        "uncertainty_scale",
        "initial_error",
        "q_bound",
    },
    "axes": None,
    "tune": {"trials", "weights", "study", "seed"},
}
_TUNE_ONLY = "applies to fosmc tune only; remove it from a sweep file"
_SWEEP_ONLY = ("does not apply to fosmc tune: each trial runs the nominal plant of the case (no "
               "perturbation, scaling or initial offset; the Monte Carlo belongs to fosmc sweep) "
               "and [tune] has its own seed; remove it")  # fmt: skip
_NOT_FOR = {
    "sweep": {"tune": _TUNE_ONLY},
    "tune": {"sweep": _SWEEP_ONLY, "robot.perturbation": _SWEEP_ONLY,
             "scenario.disturbance_scale": _SWEEP_ONLY, "scenario.uncertainty_scale": _SWEEP_ONLY,
             "scenario.initial_error": _SWEEP_ONLY},
}  # fmt: skip


def _range(src, key, v) -> tuple[float, float]:
    if _is_real(v):
        return (float(v), float(v))
    if isinstance(v, list) and len(v) == 2:
        return (v[0], v[1])
    raise ConfigError(src, key, f"must be a number or [low, high], got {describe(v)}")


def from_dict(data: dict, source: str = "<dict>", command: str = "sweep") -> Sweep:
    """Build a Sweep from the parsed TOML structure; unknown keys are errors.

    Parameters
    ----------
    data : dict
        The parsed file.
    source : str
        Its name, for messages.
    command : {"sweep", "tune"}
        Who reads it: a sweep file has no ``[tune]``; a tune file has no
        ``[sweep]`` and none of the keys of the Monte Carlo draws.
    """
    not_for = _NOT_FOR[command]
    for sec, val in data.items():
        if sec not in _SECTIONS:
            valid = ", ".join(s for s in _SECTIONS if s not in not_for)
            raise ConfigError(source, sec, f"unknown section; valid sections are {valid}")
        if sec in not_for:
            raise ConfigError(source, sec, not_for[sec])
        if not isinstance(val, dict):
            raise ConfigError(source, sec, f"must be a table, got {describe(val)}")
        allowed = _SECTIONS[sec]
        if allowed is not None:
            for k in val:
                if f"{sec}.{k}" in not_for:
                    raise ConfigError(source, f"{sec}.{k}", not_for[f"{sec}.{k}"])
                if k not in allowed:
                    valid = ", ".join(sorted(a for a in allowed if f"{sec}.{a}" not in not_for))
                    raise ConfigError(source, f"{sec}.{k}", f"unknown key; valid keys are {valid}")
    ctrl = data.get("controller", {})
    if "name" not in ctrl:
        raise ConfigError(source, "controller.name", "missing (required)")
    if not isinstance(ctrl.get("gains", {}), dict):
        raise ConfigError(source, "controller.gains", "must be a table of gain = value")
    grid, rand = {}, {}
    for k, v in data.get("axes", {}).items():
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
    sw, rb, sc = data.get("sweep", {}), data.get("robot", {}), data.get("scenario", {})
    kw: dict[str, Any] = {
        "controller": ctrl["name"], "gains": dict(ctrl.get("gains", {})), "grid": grid,
        "random": rand, "source": source,
    }  # fmt: skip
    for key in ("runs", "seed"):
        if key in sw:
            kw[key] = sw[key]
    if "metrics" in sw:
        if not isinstance(sw["metrics"], list):
            raise ConfigError(source, "sweep.metrics", "must be a list of metric names")
        kw["metrics"] = tuple(sw["metrics"])
    if "name" in rb:
        kw["robot"] = rb["name"]
    for key in ("perturbation",):
        if key in rb:
            kw[key] = rb[key]
    for key in ("viscous", "coulomb"):
        if key in rb:
            kw[key] = tuple(rb[key]) if isinstance(rb[key], list) else rb[key]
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


def load_sweep(path: str | Path, command: str = "sweep") -> Sweep:
    """Read and validate a TOML sweep file; errors name the file, the key and the reason.

    ``command="tune"`` reads it as ``fosmc tune`` does (see :func:`from_dict`).
    """
    path = Path(path)
    return from_dict(read_toml(path), str(path), command)


def read_toml(path: Path) -> dict:
    """Parse a TOML file; a missing, unreadable or malformed file is a ConfigError naming it."""
    try:
        return tomllib.loads(Path(path).read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(str(path), "<file>", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "<file>", "is a folder, not a file") from None
    except OSError as exc:
        raise ConfigError(str(path), "<file>", f"cannot read it: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), "<file>", f"not UTF-8 text: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "<file>", f"not valid TOML: {exc}") from None


# --- fingerprints ----------------------------------------------------------------------------
_FIELD_KEYS = {
    "controller": "controller.name", "gains": "controller.gains", "grid": "axes",
    "random": "axes", "runs": "sweep.runs", "seed": "sweep.seed", "metrics": "sweep.metrics",
    "robot": "robot.name", "perturbation": "robot.perturbation", "viscous": "robot.viscous",
    "coulomb": "robot.coulomb",
}  # fmt: skip


def _canonical(obj: object) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def _digest(obj: object) -> str:
    return hashlib.sha256(_canonical(obj)).hexdigest()


def config_dict(sw: Sweep) -> dict:
    """The resolved description as plain JSON data (every field but ``source``)."""
    d = {f.name: getattr(sw, f.name) for f in dataclasses.fields(sw) if f.name != "source"}
    return json.loads(_canonical(d))


def fingerprint(sw: Sweep) -> str:
    """SHA-256 of the resolved description: equal for equal sweeps, whatever the file says."""
    return _digest(config_dict(sw))


def key_of(field: str) -> str:
    """The TOML key of a :class:`Sweep` field (``horizon`` -> ``scenario.horizon``)."""
    return _FIELD_KEYS.get(field, f"scenario.{field}")


def differences(old: dict, new: dict) -> list[str]:
    """The keys of two resolved descriptions that differ, as ``key: old -> new``."""
    out = []
    for k in sorted(set(old) | set(new)):
        if old.get(k) != new.get(k):
            out.append(f"{key_of(k)}: {old.get(k)!r} -> {new.get(k)!r}")
    return out


def _from_config(cfg: dict, source: str) -> Sweep:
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


def spec_hash(fp: str, spec: RunSpec) -> str:
    """The hash of one run: the sweep's fingerprint and everything drawn for the run."""
    return _digest({"sweep": fp, "spec": dataclasses.asdict(spec)})


def _read_meta(path: Path, kind: str) -> dict:
    """A folder's ``sweep.json`` or ``tune.json``; a damaged one is a ValueError naming it."""
    try:
        meta = json.loads(path.read_bytes())
    except (OSError, ValueError) as exc:
        raise ConfigChangedError(f"{path} is damaged ({exc}); use --restart to start over, or "
                                 "choose another --out") from None  # fmt: skip
    if not (isinstance(meta, dict) and meta.get("kind") == kind and "fingerprint" in meta
            and isinstance(meta.get("config"), dict)):  # fmt: skip
        raise ConfigChangedError(f"{path} is not a fosmc {kind} record; use --restart to start "
                                 "over, or choose another --out")  # fmt: skip
    return meta


def check_fingerprint(out: Path, kind: str, config: dict, has_work: bool, what: str) -> bool:
    """Compare the folder's stored fingerprint with ``config``'s; write it if there is none.

    Parameters
    ----------
    out : Path
        The output folder (locked by the caller).
    kind : {"sweep", "tune"}
        The record, ``out/<kind>.json``.
    config : dict
        The resolved configuration (JSON data).
    has_work : bool
        Whether the folder holds results without which a missing record is fine.
    what : str
        The results, for the message ("runs", "trials").

    Returns
    -------
    bool
        True if the record was there and matches, False if it was written now.

    Raises
    ------
    ConfigChangedError
        If the stored configuration differs (the message lists the keys), or
        results are there without a record.
    """
    path = out / f"{kind}.json"
    fp = _digest(config)
    if path.exists() or path.is_symlink():
        meta = _read_meta(path, kind)
        if meta["fingerprint"] == fp:
            return True
        diff = differences(meta["config"], config)
        shown = "; ".join(diff[:6]) + (f"; and {len(diff) - 6} more" if len(diff) > 6 else "")
        raise ConfigChangedError(
            f"{out} holds the {what} of a different configuration ({shown or 'fingerprint'}); "
            f"run with --restart to discard them and start over, or choose another --out"
        )
    if has_work:
        raise ConfigChangedError(
            f"{out} holds {what} but no {kind}.json (written by an older fosmc, or not by fosmc "
            f"{kind}), so they cannot be checked against this configuration; run with --restart "
            "to discard them, or choose another --out"
        )
    from .. import __version__

    meta = {"kind": kind, "fingerprint": fp, "fosmc": __version__, "config": config}
    atomic_write_text(path, json.dumps(meta, indent=1, allow_nan=True) + "\n")
    return False


# --- one run --------------------------------------------------------------------------------
def _robot(sw: Sweep, spec: RunSpec):
    # friction is perturbed with the same per-joint factors as the rotor inertias
    fs = np.asarray(spec.motor_scale)
    friction = {
        "viscous": (np.asarray(sw.viscous) * fs).tolist() if sw.viscous else None,
        "coulomb": (np.asarray(sw.coulomb) * fs).tolist() if sw.coulomb else None,
    }
    if sw.robot == "Puma560":
        nom = robots.Puma560()
        plant = robots.Puma560(
            nom.inertia_constants * np.asarray(spec.inertia_scale),
            nom.motor_inertia * np.asarray(spec.motor_scale),
            nom.gravity_terms * np.asarray(spec.gravity_scale),
            **friction,
        )
        return plant, nom
    if sw.robot == "Puma560Corke":
        base = robots.puma560_corke(3)
        links = [dataclasses.replace(lk, mass=lk.mass * s,
                                     inertia=np.asarray(lk.inertia_matrix()) * s)
                 for lk, s in zip(base.links, spec.gravity_scale[:3], strict=True)]  # fmt: skip
        plant = robots.DHRobot(links, base.gravity_vector, base.name, **friction)
        return plant, base
    base = _urdf(sw.robot)  # a URDF robot: each link's mass and inertia scaled together
    k = np.asarray(spec.inertia_scale[: base.n_dof])
    arrays = {"parent": base.parent, "R0": base.R0, "p0": base.p0, "axis": base.axis,
              "mass": base.masses * k, "com": base.coms,
              "inertia": base.inertias * k[:, None, None], "armature": base.armature}  # fmt: skip
    fr = {key: (None if v is None else v[: base.n_dof]) for key, v in friction.items()}
    plant = robots.URDFRobot(arrays, base.gravity_vector, base.joint_names, base.name, **fr)
    return plant, base


def _urdf(spec: str):
    from ..robots.urdf import example_urdf

    path = example_urdf(spec) if spec in ("puma560", "ur5", "panda") else spec
    return robots.URDFRobot.from_urdf(path)


def run_one(sw: Sweep, spec: RunSpec, traces: Path | None = None) -> dict:
    """Simulate one run; return its tidy row (parameters, seed, metrics, status).

    A run that diverges or raises is recorded in the row (``status``
    "diverged" or "error"). With ``traces``, the run's time series is saved
    there atomically as ``run-NNNNNN.npz``; if that write fails the
    ``OSError`` is raised, so that the run is not committed as done.
    """
    row: dict[str, Any] = {"index": spec.index, "seed": spec.seed}
    row |= {f"gain.{k}": v for k, v in spec.gains.items()}
    row |= {"disturbance_scale": spec.disturbance_scale,
            "uncertainty_scale": spec.uncertainty_scale}  # fmt: skip
    res = None
    try:
        ctrl = control.get(sw.controller).paper().replace(**spec.gains)
        plant, nominal = _robot(sw, spec)
        if plant.n_dof == 3:
            sc = scenarios.paper_case(sw.case, sw.horizon)
            ext = np.array([spec.uncertainty_scale, spec.disturbance_scale]) * (sw.case == 2)
            sc = sc.replace(q0=sc.q0 + np.asarray(spec.q0_offset), external_params=ext)
        else:  # another arm: a joint sinusoid (the paper's τ_f, τ_d are for 3 joints)
            sc = scenarios.joint_sinusoid(plant.n_dof, horizon=sw.horizon)
        res = simulate(plant, ctrl, sc, dt=sw.dt, control_dt=sw.control_dt, nominal=nominal,
                       q_bound=sw.q_bound, seed=spec.seed % (2**31))  # fmt: skip
        for m in sw.metrics:
            if m == "settling_time":
                v = metrics.settling_time(res, 1e-2)
            elif m == "control_effort":
                v = [metrics.control_effort(res)]
            else:
                v = getattr(metrics, m)(res)
            v = np.atleast_1d(v)
            if v.size == 1:
                row[m] = float(v[0])
            else:
                for j, x in enumerate(v):
                    row[f"{m}.q{j + 1}"] = float(x)
        row["status"], row["message"] = "ok", ""
    except SimulationDiverged as exc:
        row["status"], row["message"] = "diverged", str(exc)
        res = None
    except Exception as exc:  # a run that raises is recorded, the sweep goes on
        row["status"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=2)[-300:]}"
        res = None
    if traces is not None and res is not None:
        atomic_save_path(traces / f"run-{spec.index:06d}.npz", res.save)
    return row


def _run_file(fp: str, spec: RunSpec, row: dict) -> str:
    h = spec_hash(fp, spec)
    return json.dumps({"format": RUN_FORMAT, "spec": h, "row": row,
                       "sha256": _digest({"spec": h, "row": row})}, allow_nan=True)  # fmt: skip


def run_batch(sw: Sweep, specs: list[RunSpec], out: str, save_traces: bool, fp: str) -> dict:
    """Run a batch (in a worker) and commit each finished run at once, atomically.

    Returns ``{"done": [index, ...], "unsaved": [(index, message), ...]}``: a
    run whose trace or run file could not be written is not committed.
    """
    out_p = Path(out)
    traces = out_p / "traces" if save_traces else None
    done, unsaved = [], []
    for spec in specs:
        try:
            row = run_one(sw, spec, traces)
            atomic_write_text(out_p / "runs" / f"run-{spec.index:06d}.json",
                              _run_file(fp, spec, row))  # fmt: skip
        except OSError as exc:
            where = f"{exc.filename}: " if exc.filename else ""
            unsaved.append((spec.index, f"{where}{exc.strerror or exc}"))
            continue
        done.append(spec.index)
    return {"done": done, "unsaved": unsaved}


# --- the run files ----------------------------------------------------------------------------
def _scan(out: Path, specs: list[RunSpec], fp: str) -> tuple[dict[int, dict], list[tuple]]:
    """The valid run files of ``out/runs`` for this plan, and the others with the reason."""
    d = out / "runs"
    good: dict[int, dict] = {}
    problems: list[tuple[Path, str]] = []
    if not d.is_dir():
        return good, problems
    total = len(specs)
    for p in sorted(d.iterdir()):
        name = p.name
        if name.startswith("."):  # our temporary files
            continue
        m = _RUN_NAME.fullmatch(name)
        if not m:
            problems.append((p, "not a run file (the name is not run-NNNNNN.json)"))
            continue
        i = int(m[1])
        if i >= total:
            problems.append((p, f"run {i} is not in this sweep, whose runs are 0-{total - 1}"))
            continue
        if name != f"run-{i:06d}.json":
            problems.append((p, f"not the name of run {i} (run-{i:06d}.json)"))
            continue
        if p.is_symlink() or not p.is_file():
            problems.append((p, "not a regular file"))
            continue
        try:
            body = json.loads(p.read_bytes())
        except (OSError, ValueError) as exc:
            problems.append((p, f"truncated or unreadable ({type(exc).__name__}: {exc})"))
            continue
        if not (isinstance(body, dict) and set(body) == {"format", "spec", "row", "sha256"}
                and isinstance(body["row"], dict)):  # fmt: skip
            problems.append((p, "not a run file of this fosmc version"))
            continue
        if body["sha256"] != _digest({"spec": body["spec"], "row": body["row"]}):
            problems.append((p, "edited: its checksum does not match its content"))
            continue
        if body["spec"] != spec_hash(fp, specs[i]) or body["row"].get("index") != i:
            problems.append((p, f"not run {i} of this sweep (its spec hash differs: another "
                             "sweep's file)"))  # fmt: skip
            continue
        good[i] = body["row"]
    return good, problems


def _warn_problems(folder: Path, problems: list[tuple[Path, str]]) -> None:
    if not problems:
        return
    shown = "; ".join(f"{p.name}: {why}" for p, why in problems[:5])
    more = f"; and {len(problems) - 5} more" if len(problems) > 5 else ""
    msg = (f"{folder}: {len(problems)} file(s) not counted ({shown}{more}); a run of the "
           "sweep whose file is bad is run again")  # fmt: skip
    warnings.warn(msg, SweepWarning, stacklevel=3)


def _clear(out: Path) -> None:
    """Remove a folder's runs, traces, table and record (``restart``)."""
    for sub, pattern in (("runs", "run-*.json"), ("runs", ".run-*"), ("traces", "run-*.npz"),
                         ("traces", ".run-*")):  # fmt: skip
        for p in (out / sub).glob(pattern):
            p.unlink(missing_ok=True)
    for name in ("results.parquet", "results.csv", "sweep.json"):
        (out / name).unlink(missing_ok=True)


def _remove_temps(out: Path) -> None:
    """Temporary files left by a killed run (the caller holds the folder's lock)."""
    for sub in ("runs", "traces"):
        for p in (out / sub).glob(".run-*"):
            p.unlink(missing_ok=True)
    for p in out.glob(".results.*"):
        p.unlink(missing_ok=True)


def stored_sweep(out: str | Path) -> Sweep:
    """The sweep recorded in ``out/sweep.json``."""
    path = Path(out) / "sweep.json"
    if not path.exists():
        raise ValueError(f"{out} has no sweep.json: not a folder of fosmc sweep (or of an older "
                         "fosmc)")  # fmt: skip
    return _from_config(_read_meta(path, "sweep")["config"], str(path))


def read_rows(out: str | Path, sw: Sweep | None = None, *, warn: bool = True) -> list[dict]:
    """Every committed run of the sweep, sorted by index; other files are not counted.

    Parameters
    ----------
    out : path
        The sweep's folder.
    sw : Sweep, optional
        The sweep; default the one recorded in ``out/sweep.json``.
    warn : bool
        Name the files that are not valid runs of the sweep in a :class:`SweepWarning`.
    """
    out = Path(out)
    sw = stored_sweep(out) if sw is None else sw
    good, problems = _scan(out, sw.plan(), fingerprint(sw))
    if warn:
        _warn_problems(out / "runs", problems)
    return [good[i] for i in sorted(good)]


def write_table(out: Path, rows: list[dict]) -> Path:
    """Write the tidy table of ``rows`` (Parquet if pyarrow, else CSV), atomically."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
        return atomic_write_text(out / "results.csv", buf.getvalue())
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    return atomic_write(out / "results.parquet", lambda fh: pq.write_table(table, fh))


# --- processes --------------------------------------------------------------------------------
def _proc_start(pid: int) -> str | None:
    """The start time of process ``pid`` (from /proc), or None if it is gone or a zombie."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read().decode("ascii", "replace")
    except FileNotFoundError:
        return None
    except OSError:
        return "?"
    fields = stat.rsplit(")", 1)[-1].split()
    if not fields or fields[0] in ("Z", "X"):
        return None
    return fields[19] if len(fields) > 19 else "?"


def _alive(pid: int, start: str | None) -> bool:
    if os.path.isdir("/proc"):
        now = _proc_start(pid)
        return now is not None and (start is None or now == start)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def worker_init(parent: int, start: str | None = None) -> None:
    """Set up a worker process: ignore Ctrl-C (the parent stops it), die with the parent.

    The parent's death is noticed twice: by the kernel (``PR_SET_PDEATHSIG``
    on Linux, for a worker forked by the parent), and by a thread that checks
    every half second that the parent (pid and start time) still exists.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    if start is None:
        start = _proc_start(parent)
    if not _alive(parent, start):
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if not _alive(parent, start):
                os._exit(1)

    threading.Thread(target=watch, name="fosmc-parent-watch", daemon=True).start()
    warnings.showwarning = _show_warning


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """One line per warning: ``fosmc: warning: <message>``."""
    with contextlib.suppress(OSError, ValueError):
        print(f"fosmc: warning: {message}", file=file or sys.stderr, flush=True)


@contextlib.contextmanager
def sigint_blocked() -> Iterator[None]:
    """Hold Ctrl-C back while worker processes are forked (they inherit the mask)."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not \
            threading.main_thread():  # fmt: skip
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore Ctrl-C while child processes are started, so that they inherit ``SIG_IGN``.

    A Ctrl-C in this window (the start of a Dask cluster) is acted on at its end.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit = []
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with sigint_blocked():  # a SIGINT now stays pending until the mask is restored ...
            yield
            signal.signal(signal.SIGINT, lambda *a: hit.append(1))
    finally:
        signal.signal(signal.SIGINT, old)  # ... and is then delivered to this handler
    if hit and callable(old):
        old(signal.SIGINT, None)


@contextlib.contextmanager
def cleanup_shielded() -> Iterator[None]:
    """Ignore further Ctrl-Cs while an interrupted run cleans up (one is enough)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def stop_processes(procs: Iterable) -> None:
    """Terminate worker processes now (SIGTERM, then SIGKILL after 1 s) and reap them."""
    procs = [p for p in procs if p is not None]
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(1.0)
            if p.is_alive():
                p.kill()
                p.join(1.0)


def _run_pool(sw, batches, out, save_traces, fp, workers, finished) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=max(1, min(workers, len(batches))),
                               initializer=worker_init,
                               initargs=(os.getpid(), _proc_start(os.getpid())))  # fmt: skip
    try:
        with sigint_blocked():
            futs = [pool.submit(run_batch, sw, b, str(out), save_traces, fp) for b in batches]
        for f in as_completed(futs):
            finished(f.result())
    except BaseException as exc:
        with cleanup_shielded():
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            stop_processes(procs)
        if isinstance(exc, BrokenProcessPool):
            raise RuntimeError(f"a worker process died ({exc}); the finished runs are saved: "
                               "run the same command to resume") from None  # fmt: skip
        raise
    pool.shutdown(wait=True)


def _run_dask(sw, batches, out, save_traces, fp, scheduler, workers, finished) -> None:
    import logging

    distributed = require("distributed", "dist", f"scheduler {scheduler!r} (Dask)")
    cluster = client = None
    futs: list = []
    try:
        # Ctrl-C is for this process, which closes the cluster: the worker processes started
        # now inherit an ignored SIGINT (their event loops then install no handler of their own)
        with sigint_ignored():
            if scheduler == "local":
                cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR,
                )  # fmt: skip
                client = distributed.Client(cluster)
            else:
                client = distributed.Client(scheduler)
        n = len(batches)
        futs = client.map(run_batch, [sw] * n, batches, [str(out)] * n, [save_traces] * n,
                          [fp] * n, pure=False)  # fmt: skip
        # the results come through the cluster's thread: this one only waits on a queue, so
        # that a Ctrl-C never lands inside Dask's own synchronisation
        for _f, result in distributed.as_completed(futs, with_results=True):
            finished(result)
    except BaseException:
        with cleanup_shielded():
            for name in ("distributed", "tornado"):  # its complaints about the tasks cut short
                logging.getLogger(name).setLevel(logging.CRITICAL)
            if cluster is None and client is not None:  # a remote cluster drops them
                with contextlib.suppress(Exception):
                    client.cancel(futs)
            _close_dask(client, cluster)
        raise
    _close_dask(client, cluster)


def _close_dask(client, cluster) -> None:
    if client is not None:
        with contextlib.suppress(Exception):
            client.close(timeout=2)
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close(timeout=2)


def run_sweep(
    sw: Sweep,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int = 4,
    save_traces: bool = False,
    progress: Callable[[int, int], None] | None = None,
    restart: bool = False,
    log: Callable[[str], None] | None = None,
) -> Path:
    """Execute a sweep into ``out``; return the path of the tidy table.

    Parameters
    ----------
    sw : Sweep
        The sweep.
    out : path
        Output folder (``sweep.json``, ``runs/`` per-run files,
        ``results.parquet`` or ``.csv``). A folder of the same sweep resumes;
        one of another sweep is refused (see ``restart``).
    scheduler : None, "local", "serial" or "tcp://host:port"
        None: a process pool over ``workers`` (default all) cores. "serial":
        in this process. "local": a Dask LocalCluster. An address: that Dask
        cluster (``workers`` does not apply).
    workers : int, optional
        Processes of the pool or of the LocalCluster, >= 1.
    batch_size : int
        Runs per task, >= 1.
    save_traces : bool
        Also store each run's full time series under ``out/traces``.
    progress : callable, optional
        ``progress(done, total)`` at the start and after each finished batch.
    restart : bool
        Discard the folder's runs (of whatever sweep) and start over.
    log : callable, optional
        Receives one-line notes, such as how many runs a resumed sweep had done.

    Raises
    ------
    ConfigChangedError
        If ``out`` holds runs of another sweep (and not ``restart``).
    FolderBusyError
        If another sweep is running into ``out``.
    SweepIncomplete
        If some runs could not be saved (the table holds the others).
    MissingExtraError
        If the Dask scheduler is asked for without the ``dist`` extra.

    Warns
    -----
    SweepWarning
        For each file of ``out/runs`` that is not a valid run of this sweep
        (stray, truncated, edited or another sweep's); it is not counted.
    """
    from .._validation import check_int, check_type

    check_type("sw", sw, Sweep, "a fosmc.experiments.sweep.Sweep")
    if workers is not None:
        workers = check_int("workers", workers, 1)
    batch_size = check_int("batch_size", batch_size, 1)
    if scheduler is not None and not isinstance(scheduler, str):
        raise TypeError(f"scheduler must be None or a string, got {scheduler!r}")
    remote = scheduler not in (None, "serial", "local")
    if remote and workers is not None:
        raise ValueError("workers does not apply to a remote Dask cluster, whose workers are "
                         "its own")  # fmt: skip
    if scheduler == "local" or remote:
        require("distributed", "dist", f"scheduler {scheduler!r} (Dask)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out, "fosmc sweep"):
        runs = out / "runs"
        if restart:
            _clear(out)
        has_runs = runs.is_dir() and any(runs.glob("run-*.json"))
        fp = fingerprint(sw)
        check_fingerprint(out, "sweep", config_dict(sw), has_runs, "runs")
        runs.mkdir(exist_ok=True)
        if save_traces:
            (out / "traces").mkdir(exist_ok=True)
        _remove_temps(out)
        specs = sw.plan()
        good, problems = _scan(out, specs, fp)
        _warn_problems(runs, problems)
        todo = [s for s in specs if s.index not in good]
        total, n_done = len(specs), len(specs) - len(todo)
        if n_done and log is not None:
            log(f"resuming: {n_done} of {total} runs already done in {out}")
        if progress:
            progress(n_done, total)
        unsaved: list[tuple[int, str]] = []

        def finished(result: dict) -> None:
            nonlocal n_done
            n_done += len(result["done"]) + len(result["unsaved"])
            unsaved.extend(result["unsaved"])
            if progress:
                progress(n_done, total)

        batches = [todo[i : i + batch_size] for i in range(0, len(todo), batch_size)]
        n_workers = workers or os.cpu_count() or 1
        if batches and (scheduler == "serial" or (scheduler is None and n_workers == 1)):
            for b in batches:
                finished(run_batch(sw, b, str(out), save_traces, fp))
        elif batches and scheduler is None:
            _run_pool(sw, batches, out, save_traces, fp, n_workers, finished)
        elif batches:
            _run_dask(sw, batches, out, save_traces, fp, scheduler, workers, finished)
        good, _ = _scan(out, specs, fp)  # the files are the truth
        table = write_table(out, [good[i] for i in sorted(good)])
        if len(good) < total:
            first = f" (first: run {unsaved[0][0]}: {unsaved[0][1]})" if unsaved else ""
            raise SweepIncomplete(
                f"{total - len(good)} of {total} runs could not be saved{first}; {table} holds "
                f"the other {len(good)}; run the same command to do the missing runs"
            )
    return table


def summarize(rows: list[dict], worst: int = 5) -> str:
    """Distribution of each metric over the successful runs, and the worst runs."""
    ok = [r for r in rows if r.get("status") == "ok"]
    lines = [f"{len(rows)} runs: {len(ok)} ok, {len(rows) - len(ok)} failed"]
    skip = {"index", "seed", "status", "message", "disturbance_scale", "uncertainty_scale"}
    keys = [k for k in (ok[0] if ok else {}) if k not in skip and not k.startswith("gain.")]
    if ok:
        lines.append(f"{'metric':<24}{'min':>11}{'median':>11}{'mean':>11}{'p95':>11}{'max':>11}")
        for k in keys:
            v = np.array([r[k] for r in ok], dtype=float)
            fin = v[np.isfinite(v)]
            if fin.size == 0:
                lines.append(f"{k:<24}{'(no finite values)':>55}")
                continue
            q = [fin.min(), np.median(fin), fin.mean(), np.percentile(fin, 95), fin.max()]
            lines.append(f"{k:<24}" + "".join(f"{x:>11.4g}" for x in q))
        rms_keys = [k for k in keys if k.startswith("rms")]
        if rms_keys:
            ranked = sorted(ok, key=lambda r: -max(r[k] for k in rms_keys))[:worst]
            lines.append(f"worst {len(ranked)} runs by max RMS:")
            for r in ranked:
                g = ", ".join(f"{k[5:]}={v:.4g}" for k, v in r.items()
                              if k.startswith("gain.") and isinstance(v, float))  # fmt: skip
                lines.append(f"  run {r['index']}: max RMS {max(r[k] for k in rms_keys):.4g}"
                             f" {g}")  # fmt: skip
    failed = [r for r in rows if r.get("status") != "ok"]
    for r in failed[:worst]:
        lines.append(f"  run {r['index']} {r['status']}: {r['message'][:160]}")
    return "\n".join(lines)
