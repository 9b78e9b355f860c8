"""The sweep's schema: the :class:`Sweep` description, its validation and its TOML layout.

Every key of a sweep file, its type and its range are checked here, before
anything runs; an error names the file, the key path and the reason (see
:class:`~fosmc.experiments.sweep.checks.ConfigError`). The layout is documented in
:mod:`fosmc.experiments.sweep.study`. ``fosmc tune`` reads the same sections with
a ``[tune]`` section of its own, which it checks itself
(:mod:`fosmc.experiments.tune.search`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ... import control
from ...sim.many import ENGINES
from .checks import (
    EXPECTED,
    ConfigError,
    check_gains,
    check_number,
    check_positive_int,
    describe,
    gain_kinds,
    gain_value,
    is_real,
    try_gains,
)
from .plan import RunSpec, plan_runs
from .registry import ROBOTS, SCENARIOS, default_scenario, make_robot

__all__ = ["METRICS", "Sweep", "validate"]

METRICS = ("rms", "peak_torque", "chattering", "control_effort", "settling_time", "iae")
PLAN_BYTES_PER_RUN = 4096  # one run's spec, hash and row in memory (measured: about 3 KB)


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
        one of the examples ``"puma560"``, ``"ur5"``, ``"panda"``.
    perturbation : float
        Relative spread p, in [0, 1): each of the robot's inertial and gravity
        constants and each joint's friction is scaled by its own factor drawn
        from U(1 - p, 1 + p).
    viscous, coulomb : tuple of float
        Friction of the true plant, one value per joint (empty: none).
    scenario : {None, "paper", "joint_sinusoid"}
        The paper's case ``case``, or a joint sinusoid; None chooses by the
        robot (:func:`fosmc.experiments.sweep.registry.default_scenario`: the
        paper's case for a 3-joint arm). A joint sinusoid has no ``case``,
        disturbance or uncertainty scale, which must keep their defaults.
    case : int
        The paper's scenario, 1 or 2.
    horizon, dt, control_dt : float
        Simulation settings, s; the horizon is an integer multiple of ``dt``.
    disturbance_scale, uncertainty_scale : (float, float)
        Uniform ranges of the scaling of τ_d and τ_f.
    initial_error : float
        Half-width of the uniform offset added to each joint's q(0), rad.
    q_bound : float
        Divergence threshold on |q - q_d|, rad.
    metrics : tuple of str
        Metrics kept per run (see ``METRICS``).
    engine : {"simulate", "runs", "auto", "lanes"}
        The loop of each task's runs (:func:`fosmc.sim.many.simulate_many`):
        "simulate" (each run by :func:`fosmc.simulate`, its numbers to the bit)
        or a batch engine; "auto" puts a task's runs on the vectorised lane
        engine where it applies (the PUMA 560 with the paper's scenario), to
        rounding. Part of the fingerprint unless "simulate".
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
    scenario: str | None = None
    case: int = 2
    horizon: float = 10.0
    dt: float = 1e-4
    control_dt: float = 1e-3
    disturbance_scale: tuple = (1.0, 1.0)
    uncertainty_scale: tuple = (1.0, 1.0)
    initial_error: float = 0.0
    q_bound: float = 10.0
    metrics: tuple = ("rms", "peak_torque", "chattering", "control_effort", "settling_time")
    engine: str = "simulate"
    source: str = "<python>"

    def __post_init__(self) -> None:
        for name, value in validate(self).items():
            object.__setattr__(self, name, value)

    @property
    def n_runs(self) -> int:
        """Total number of runs."""
        return math.prod(len(v) for v in self.grid.values()) * self.runs

    def plan(self) -> list[RunSpec]:
        """Every run of the sweep, in index order (deterministic); see :func:`plan_runs`.

        Returns
        -------
        list of RunSpec
            One spec per run, ``spec.index`` from 0 to :attr:`n_runs` - 1.
        """
        return plan_runs(self)


def _robot_dof(src: str, name: str) -> int:
    try:
        return make_robot(name).n_dof
    except ImportError as exc:
        raise ConfigError(src, "robot.name", f"a URDF robot needs the optional dependency "
                          f"{exc.name!r}: pip install 'fosmc[urdf]'") from None  # fmt: skip
    except (ValueError, OSError, TypeError) as exc:
        raise ConfigError(src, "robot.name", f"not one of {', '.join(ROBOTS)}, and not a "
                          f"usable URDF: {exc}") from None  # fmt: skip


def _check_sizes(sw: Sweep, n: int, n_steps: int) -> None:
    """Refuse a sweep whose arrays cannot fit in memory, before anything is allocated."""
    from ...sim.memory import format_bytes as fmt
    from ...sim.memory import memory_limit

    limit, where = memory_limit()
    per_run = (n_steps + 1) * (6 * n + 1) * 8  # T, Q, QD, QR, TAU, S and the adaptive state
    if per_run > limit:
        raise ConfigError(sw.source, "scenario.horizon",
                          f"{sw.horizon:g} s at dt = {sw.dt:g} s is {n_steps} steps, whose arrays "
                          f"need {per_run} bytes ({fmt(per_run)}) per run, more than the "
                          f"{fmt(limit)} one run may take ({where}); shorten the horizon or "
                          "raise dt")  # fmt: skip
    n_runs = sw.n_runs
    plan = n_runs * PLAN_BYTES_PER_RUN
    if plan > limit:
        points = n_runs // sw.runs
        key = "sweep.runs" if sw.runs * PLAN_BYTES_PER_RUN > limit or points == 1 else "axes"
        raise ConfigError(sw.source, key,
                          f"{sw.runs} runs x {points} grid points = {n_runs} runs, whose plan and "
                          f"table need about {plan} bytes ({fmt(plan)}), more than the "
                          f"{fmt(limit)} available ({where}); split the sweep")  # fmt: skip


def _check_axes(sw: Sweep, gains: dict) -> tuple[dict, dict]:
    src, cls = sw.source, control.get(sw.controller)
    kinds = gain_kinds(cls)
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
        grid[k] = [gain_value(src, f"axes.{k}", kinds[k], v) for v in vals]
        for v in grid[k]:
            try_gains(src, f"axes.{k}", cls, gains | {k: v})
    rand = {}
    for k, spec in sw.random.items():
        if not isinstance(spec, tuple | list) or len(spec) != 3:
            raise ConfigError(src, f"axes.{k}", "a random axis is (low, high, log)")
        lo, hi, log = spec
        if kinds[k] != "number":
            raise ConfigError(src, f"axes.{k}", f"a random axis needs a numeric gain; {k} is "
                              f"{EXPECTED[kinds[k]]}")  # fmt: skip
        if not isinstance(log, bool):
            raise ConfigError(src, f"axes.{k}.log", f"expected true or false, got {describe(log)}")
        for name, v in (("low", lo), ("high", hi)):
            if not is_real(v) or not math.isfinite(v):
                raise ConfigError(src, f"axes.{k}.{name}",
                                  f"expected a finite number, got {describe(v)}")  # fmt: skip
        if not lo < hi:
            raise ConfigError(src, f"axes.{k}", f"need low < high, got low={lo!r}, high={hi!r}")
        if log and lo <= 0:
            raise ConfigError(src, f"axes.{k}", f"a log axis needs low > 0, got {lo!r}")
        try_gains(src, f"axes.{k}.low", cls, gains | {k: float(lo)})
        try_gains(src, f"axes.{k}.high", cls, gains | {k: float(hi)})
        rand[k] = (float(lo), float(hi), log)
    return grid, rand


def _check_robot(sw: Sweep) -> tuple[int, dict]:
    src = sw.source
    if not isinstance(sw.robot, str) or not sw.robot:
        raise ConfigError(src, "robot.name", f"expected a string, got {describe(sw.robot)}")
    check_number(src, "robot.perturbation", sw.perturbation, 0.0, 1.0, hi_open=True)
    friction = {}
    for key in ("viscous", "coulomb"):
        v = getattr(sw, key)
        if not isinstance(v, list | tuple) or any(not is_real(x) or not x >= 0 for x in v):
            raise ConfigError(src, f"robot.{key}", f"must be an array of numbers >= 0, got "
                              f"{describe(v)}")  # fmt: skip
        friction[key] = tuple(float(x) for x in v)
    n = _robot_dof(src, sw.robot)
    for key in ("viscous", "coulomb"):
        if friction[key] and len(friction[key]) != n:
            raise ConfigError(src, f"robot.{key}", f"must have {n} values for this robot, got "
                              f"{len(friction[key])}")  # fmt: skip
    return n, friction


def _check_scenario(sw: Sweep, n: int) -> dict[str, Any]:
    src = sw.source
    name = default_scenario(n) if sw.scenario is None else sw.scenario
    if not isinstance(name, str) or name not in SCENARIOS:
        raise ConfigError(src, "scenario.name", f"must be one of {', '.join(SCENARIOS)}, got "
                          f"{describe(name)}")  # fmt: skip
    if name == "paper" and n != 3:
        raise ConfigError(src, "scenario.name", f"the paper's case is for 3 joints; robot "
                          f"{sw.robot!r} has {n}: use \"joint_sinusoid\"")  # fmt: skip
    if isinstance(sw.case, bool) or sw.case not in (1, 2) or not isinstance(sw.case, int):
        raise ConfigError(src, "scenario.case", f"must be 1 or 2, got {describe(sw.case)}")
    for key in ("horizon", "dt", "control_dt", "q_bound"):
        check_number(src, f"scenario.{key}", getattr(sw, key), 0.0, None, lo_open=True)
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
        check_number(src, f"scenario.{key}", lo, 0.0, None)
        check_number(src, f"scenario.{key}", hi, lo, None)
        scales[key] = (float(lo), float(hi))
    check_number(src, "scenario.initial_error", sw.initial_error, 0.0, None)
    if name == "joint_sinusoid":
        defaults = {"case": 2, "disturbance_scale": (1.0, 1.0), "uncertainty_scale": (1.0, 1.0)}
        for key, default in defaults.items():
            if scales.get(key, getattr(sw, key)) != default:
                raise ConfigError(src, f"scenario.{key}",
                                  f"does not apply to robot {sw.robot!r} ({n} joints), which "
                                  "tracks a joint sinusoid without the paper's case; "
                                  "remove it")  # fmt: skip
    _check_sizes(sw, n, n_steps)
    return {"scenario": name, **scales, "horizon": float(sw.horizon), "dt": float(sw.dt),
            "control_dt": float(sw.control_dt), "initial_error": float(sw.initial_error),
            "q_bound": float(sw.q_bound)}  # fmt: skip


def validate(sw: Sweep) -> dict[str, Any]:
    """Check a sweep before anything starts.

    Parameters
    ----------
    sw : Sweep
        The description, as given.

    Returns
    -------
    dict
        The fields whose values are normalised (numbers as floats, sequences
        as tuples, the scenario chosen), for :class:`Sweep` to store.

    Raises
    ------
    ConfigError
        Naming the key of the first invalid value.
    """
    src = sw.source
    if not isinstance(sw.controller, str) or sw.controller not in control.available():
        raise ConfigError(src, "controller.name",
                          f"unknown controller {sw.controller!r}; available: "
                          f"{', '.join(control.available())}")  # fmt: skip
    gains = check_gains(src, "controller.gains", sw.controller, sw.gains)
    grid, rand = _check_axes(sw, gains)
    check_positive_int(src, "sweep.runs", sw.runs)
    if not isinstance(sw.seed, int) or isinstance(sw.seed, bool) or sw.seed < 0:
        raise ConfigError(src, "sweep.seed", f"must be an integer >= 0, got {describe(sw.seed)}")
    if not isinstance(sw.metrics, list | tuple) or not sw.metrics:
        raise ConfigError(src, "sweep.metrics", "must be a non-empty list of metric names")
    for m in sw.metrics:
        if m not in METRICS:
            raise ConfigError(src, "sweep.metrics",
                              f"unknown metric {m!r}; available: {', '.join(METRICS)}")  # fmt: skip
    if sw.engine not in ENGINES:
        raise ConfigError(src, "sweep.engine", f"must be one of {', '.join(ENGINES)}, got "
                          f"{describe(sw.engine)}")  # fmt: skip
    if not isinstance(sw.source, str):
        raise ConfigError("<python>", "source", f"expected a string, got {describe(sw.source)}")
    n, friction = _check_robot(sw)
    return {"gains": gains, "grid": grid, "random": rand,
            "perturbation": float(sw.perturbation), **friction, **_check_scenario(sw, n),
            "metrics": tuple(sw.metrics)}  # fmt: skip
