"""The batch engine: B closed loops of one robot model and one law in one compiled call.

:func:`simulate_batch` takes one robot model and, per run, a controller (one
class, any gains), a scenario (one reference and disturbance function, any
parameters and initial state), a true plant (the model's class with any
parameter vector: the plant's perturbation), a :class:`~fosmc.sim.Drive` and
:class:`~fosmc.sim.Bounds`. Every run is checked as :func:`fosmc.simulate`
checks it (:func:`~fosmc.sim.closed_loop.closed_loop`), then the batch is
packed run-first into arrays and run by one compiled call
(:func:`fosmc.sim._batch_bind.batch_loop_for`), whose runs are spread over
threads (it releases the GIL). Each run accumulates the metrics of
:mod:`fosmc.metrics` as
it goes, and stops on its own when it diverges; only the runs listed in
``trace`` keep their full time series.

Two engines run a batch (``engine``):

- **the lane engine** (:mod:`fosmc.sim._lane_template`), for the AKB PUMA 560
  with the paper's disturbance and reference functions, any drive: up to 64
  runs integrated together with the run innermost, so that LLVM vectorises
  the plant, the reference and the metrics across them (sines by
  :func:`fosmc._lane_math.sincos`; each run's noise from a generator of its
  own that draws numba's stream for its seed, :mod:`fosmc.sim._lane_rng`),
  and the control tick too for FoFxNTSM's and AFoFxNTSM's SOE laws on the
  AKB nominal model (:mod:`fosmc.sim._lane_tick`; other laws tick run by
  run). It equals :func:`fosmc.simulate` to rounding: over 20 s of Case 2 at
  the paper's gains, AFoFxNTSM's metrics to 1.0e-11 relative, FoFxNTSM's to
  1.1e-11 (control_dt = 1e-3; at 1e-4, 5.1e-14 and 7.3e-12); a law that
  chatters hard (ATDENTSM's paper gains, in its start-up) amplifies the
  rounding, as it amplifies the difference between two CPU
  targets (``docs/speed.md``). The tests bound it at 1e-9 of a trajectory's
  scale and 1e-8 relative for the metrics (``tests/sim/test_lane_engine.py``).
- **one run at a time** (:mod:`fosmc.sim._batch_template`), for everything
  else: the same source as the single run's loop with the same inlined
  kernels and fast-math flags (:data:`fosmc.fractional.compiled.FASTMATH`),
  in one compiled function as the single run's loop is, but compiled apart
  from it; with reassociation allowed, LLVM could split a vectorised sum
  (the SOE memories' Σ w_k U_k) or fuse multiply-adds otherwise, so the
  agreement is to rounding, not to the bit by construction. Measured over
  2 s of Case 2 (control_dt = 1e-3), every registered controller, fresh or
  loaded from the cache: q, q̇ and τ are bitwise those of the single run; the
  metrics, which the batch sums in time order where NumPy sums pairwise,
  agree to at most 5.2e-14 relative. The tests bound both by 1e-12
  (tests/sim/_batch_helpers.py).

With either engine, results do not depend on the batch around a run, its
chunk or its thread (each run is seeded on its own; numba's generator is per
thread; the lane engine's loops use no fast-math, so a run rounds alike in a
vector body and in a scalar remainder).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from .._validation import check_finite_scalar, check_int, check_type
from ..law import lowered
from ..robots.base import Manipulator
from ..scenarios import Scenario
from . import _batch_template as btpl
from . import _template as tpl
from ._batch_bind import BatchLayout, batch_loop_for
from ._batch_pack import estimator_arrays, law_arrays, stack
from ._lane_batch import ENGINES, lane_chunks, lane_twins, run_lanes
from ._lane_tick import tick_twins
from .batch_result import BatchResult, finish
from .bounds import Bounds
from .closed_loop import ClosedLoop, Drive, check_periods, closed_loop
from .engine import _check_params
from .memory import format_bytes, memory_limit
from .result import SimulationResult

__all__ = ["simulate_batch"]


def _per_run(name: str, value: Any, cls: type | tuple, sizes: dict) -> Any:
    """``value`` as given if a single ``cls``; else a sequence, whose length is recorded."""
    if value is None or isinstance(value, cls):
        return value
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence | np.ndarray):
        raise TypeError(f"{name} must be one {_names(cls)} or a sequence of them, got "
                        f"{type(value).__name__}")  # fmt: skip
    sizes[name] = len(value)
    return list(value)


def _names(cls: type | tuple) -> str:
    classes = cls if isinstance(cls, tuple) else (cls,)
    return " or ".join(c.__name__ for c in classes)


def _pick(value: Any, b: int) -> Any:
    return value[b] if isinstance(value, list) else value


def _same(name: str, values: list, what: str) -> None:
    for b, v in enumerate(values):
        if v is not values[0] and v != values[0]:
            raise ValueError(f"every run of a batch needs the same {what}; run {b} has "
                             f"{name} = {v!r}, run 0 {values[0]!r}")  # fmt: skip


def _runs(robot, controllers, scenarios, plants, nominal, drives, bounds, dt, control_dt):
    """Every run checked by :func:`closed_loop`, and B."""
    check_type("robot", robot, Manipulator, "a fosmc.robots.Manipulator")
    sizes: dict[str, int] = {}
    if isinstance(controllers, (list, tuple)):
        controllers = list(controllers)
        sizes["controllers"] = len(controllers)
    scenarios = _per_run("scenarios", scenarios, Scenario, sizes)
    plants = _per_run("plants", plants, Manipulator, sizes)
    nominal = _per_run("nominal", nominal, Manipulator, sizes)
    drives = _per_run("drives", drives, Drive, sizes)
    bounds = _per_run("bounds", bounds, Bounds, sizes)
    if len(set(sizes.values())) > 1:
        raise ValueError("the per-run sequences must have one length B, got "
                         + ", ".join(f"{k}: {v}" for k, v in sizes.items()))  # fmt: skip
    B = next(iter(sizes.values())) if sizes else 1
    if B < 1:
        raise ValueError("a batch needs at least one run (the sequences are empty)")
    dt, control_dt, _ = check_periods(dt, control_dt)
    loops = []
    for b in range(B):
        plant, nom = _pick(plants, b), _pick(nominal, b)
        plant = robot if plant is None else plant
        nom = robot if nom is None else nom
        try:
            loops.append(closed_loop(plant, plant.n_dof, _pick(controllers, b),
                                     _pick(scenarios, b), nom, dt=dt, control_dt=control_dt,
                                     drive=_pick(drives, b), bounds=_pick(bounds, b)))  # fmt: skip
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"run {b}: {exc}") from None
    return loops


def _threads(threads: int | None, B: int) -> int:
    if threads is None:
        try:
            threads = len(os.sched_getaffinity(0))
        except AttributeError:  # pragma: no cover - not Linux
            threads = os.cpu_count() or 1
        return max(1, min(threads, B))
    return check_int("threads", threads, 1, None)


STEPS_PER_CALL = 2_000_000  # run-steps of one compiled call: about 2 s, then Ctrl-C is seen


def _spread(run, args: tuple, B: int, threads: int, n_steps: int) -> None:
    """Run ``run(*args, lo, hi)`` over chunks of the B runs on ``threads`` threads.

    The compiled loop releases the GIL; the chunks are a few times more than
    the threads, so that a thread whose runs diverged early takes another, and
    hold at most :data:`STEPS_PER_CALL` run-steps (or one run), so that a
    Ctrl-C ends the batch after the chunks in flight. Each run is seeded on its
    own, so the chunks do not change any result.
    """
    size = max(1, min(-(-B // (4 * threads)), STEPS_PER_CALL // max(1, n_steps)))
    chunks = [(lo, min(B, lo + size)) for lo in range(0, B, size)]
    if threads == 1:
        for lo, hi in chunks:
            run(*args, lo, hi)
        return
    pool = ThreadPoolExecutor(max_workers=threads)
    try:
        for f in [pool.submit(run, *args, lo, hi) for lo, hi in chunks]:
            f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _check_memory(B: int, n: int, n_steps: int, traced: int, loops: list) -> None:
    """Refuse a batch whose traces and per-run arrays would exceed :func:`memory_limit`."""
    trace = traced * (n_steps + 1) * (5 * n + 1 + 3) * 8  # T, q, q̇, q_d, τ, s, ~3 estimates
    per_run = (18 * n + 17 * n + 3 * n * n + 64) * 8  # workspace and accumulators
    need = trace + B * per_run
    limit, source = memory_limit()
    if need > limit:
        raise ValueError(f"a batch of {B} runs with {traced} traces of {n_steps} steps needs "
                         f"about {format_bytes(need)}, more than the {format_bytes(limit)} "
                         f"it may take ({source}); trace fewer runs or split the "
                         "batch")  # fmt: skip


def _check_window(t_w: float, settle: float, loop: ClosedLoop) -> tuple[float, float]:
    t_w = check_finite_scalar("t_w", t_w)
    settle = check_finite_scalar("settle", settle)
    T, dt = loop.n_steps * loop.dt, loop.dt
    startup = sum(1 for k in range(min(loop.n_steps + 1, int(t_w / dt) + 3)) if k * dt < t_w)
    steady = loop.n_steps + 1 - startup  # the start-up is a prefix of the samples
    if not (0.0 < t_w < T) or startup < 2 or steady < 2:
        raise ValueError(f"t_w must leave at least 2 samples in [0, t_w) and in [t_w, T] of "
                         f"the horizon T = {T:g} s at dt = {dt:g}, got {t_w!r}")  # fmt: skip
    if not settle > 0:
        raise ValueError(f"settle must be a band > 0 (rad), got {settle!r}")
    return t_w, settle


def simulate_batch(
    robot: Manipulator,
    controllers: Any,
    scenarios: Scenario | Sequence[Scenario],
    *,
    dt: float = 1e-4,
    control_dt: float = 1e-3,
    plants: Manipulator | Sequence[Manipulator] | None = None,
    nominal: Manipulator | Sequence[Manipulator] | None = None,
    drives: Drive | Sequence[Drive] | None = None,
    bounds: Bounds | Sequence[Bounds] | None = None,
    trace: Sequence[int] = (),
    t_w: float = 1.0,
    settle: float = 1e-2,
    threads: int | None = None,
    engine: str = "auto",
) -> BatchResult:
    """Simulate B closed loops (eq. 5) of one robot model and one law in one compiled call.

    Each argument that varies per run is a sequence of B items (all of one
    length); one item is shared by every run. Run b equals
    ``fosmc.simulate(plants[b], controllers[b], scenarios[b], dt=dt,
    control_dt=control_dt, nominal=nominal[b], drive=drives[b],
    bounds=bounds[b])`` to rounding (see the module docstring).

    Parameters
    ----------
    robot : Manipulator
        The robot model: the plant and the controller's model of every run
        unless ``plants`` or ``nominal`` say otherwise.
    controllers : Controller or sequence of Controller
        One class (one compiled law), gains free per run.
    scenarios : Scenario or sequence of Scenario
        One reference and one disturbance function and one horizon; their
        parameters and the initial state free per run.
    dt, control_dt : float
        Plant step and control period, s, as for :func:`fosmc.simulate`.
    plants : Manipulator or sequence, optional
        The true plant of each run (the class of ``robot``, its parameters
        perturbed, e.g. ``robot.perturbed(rng, 0.1)``); default ``robot``.
    nominal : Manipulator or sequence, optional
        The controller's model; default ``robot`` (the unperturbed model).
    drives : Drive or sequence of Drive, optional
        Saturation, sensor, noise and seed, delay; default an ideal drive.
    bounds : Bounds or sequence of Bounds, optional
        Divergence thresholds; default ``Bounds()``.
    trace : sequence of int, default ()
        The runs whose full :class:`~fosmc.sim.SimulationResult` is kept.
    t_w : float, default 1
        End of the start-up window of the metrics, s (:data:`fosmc.metrics.T_W`).
    settle : float, default 1e-2
        Settling band of the error, rad (as :func:`fosmc.metrics.summary`).
    threads : int, optional
        Threads to spread the runs over; default one per available core (at
        most B). A process of a pool would pass 1.
    engine : {"auto", "lanes", "runs"}, default "auto"
        ``"lanes"``: the lane engine, which integrates up to 64 runs together
        with the runs innermost, vectorised (:mod:`fosmc.sim._lane_template`);
        it needs lane twins of the plant, disturbance and reference (the AKB
        PUMA 560 and the paper's scenario functions), takes any drive, and
        equals :func:`fosmc.simulate` to rounding.
        ``"runs"``: one run at a time, equal to :func:`fosmc.simulate` to the
        bit in practice. ``"auto"``: the lane engine where it applies.

    Returns
    -------
    BatchResult
        Per run: status, divergence time and state, metrics, saturation, traces.

    Raises
    ------
    TypeError
        If an argument has the wrong type (the run is named).
    ValueError
        If a run's settings are invalid (as for :func:`fosmc.simulate`), the
        sequences differ in length, or the runs differ in what one compiled
        loop must share (law, model and scenario functions, steps, horizon,
        parameter lengths); or ``engine="lanes"`` and the batch cannot run on
        it (the reason is given).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    loops = _runs(robot, controllers, scenarios, plants, nominal, drives, bounds, dt, control_dt)
    B, first = len(loops), loops[0]
    n, n_steps = first.n_dof, first.n_steps
    _same("n_steps", [lp.n_steps for lp in loops], "horizon and steps")
    _same("ratio", [lp.ratio for lp in loops], "control period")
    _same("class", [type(lp.controller) for lp in loops], "controller class")
    for role in ("reference", "external"):
        _same(role, [getattr(lp.scenario, role) for lp in loops], f"scenario {role} function")
    t_w, settle = _check_window(t_w, settle, first)
    threads = _threads(threads, B)
    _check_memory(B, n, n_steps, len(trace), loops)
    slots = np.full(B, -1, dtype=np.int64)
    for j, b in enumerate(trace):
        if isinstance(b, (bool, np.bool_)) or not isinstance(b, (int, np.integer)) or not (
                0 <= b < B):  # fmt: skip
            raise ValueError(f"trace must list run indices in [0, {B}), got {b!r}")
        if slots[b] >= 0:
            raise ValueError(f"trace lists run {b} twice")
        slots[b] = j
    kernels, plant_p, nom_p = [], [], []
    for b, lp in enumerate(loops):
        pk, nk = lp.plant.kernel(), lp.nominal.kernel()
        plant_p.append(_check_params(f"run {b}: plant", pk, n))
        nom_p.append(_check_params(f"run {b}: nominal", nk, n))
        kernels.append((pk.forward_dynamics(), pk.mass_bias, nk.mass_bias))
    _same("kernels", kernels, "robot model (compiled kernels)")
    lows: dict = {}
    cks = []
    for lp in loops:
        c = lp.controller
        try:
            hash(c)
            key = c
        except TypeError:  # a controller of a user's that is not hashable
            key = id(c)
        if key not in lows:
            lows[key] = lowered(c, n, first.control_dt, first.horizon)
        ck = lows[key]
        cks.append(ck)
    _same("law", [ck.law for ck in cks], "compiled law")
    _same("gains type", [type(ck.gains) for ck in cks], "gains type")
    named = isinstance(cks[0].gains, tuple)
    G = stack("gains", [np.asarray(ck.gains, dtype=float) for ck in cks])
    C, LC, cnd = law_arrays("ops.const", [ck.ops.const for ck in cks])
    S, LS, snd = law_arrays("ops.state", [tuple(a.copy() for a in ck.ops.state) for ck in cks])
    AD = stack("adapt", [ck.adapt.copy() for ck in cks])
    est, EC, EX, flags = estimator_arrays(loops, n)
    layout = BatchLayout(type(cks[0].gains) if named else None, cnd, snd, (len(EC), len(EX)))
    sc = [lp.scenario for lp in loops]
    bm = (stack("plant parameters", plant_p), stack("nominal parameters", nom_p),
          stack("reference_params", [s.reference_params for s in sc]),
          stack("external_params", [s.external_params for s in sc]),
          stack("q0", [s.q0 for s in sc]), stack("qd0", [s.qd0 for s in sc]))  # fmt: skip
    ctl = first.control_dt
    sensors = [lp.drive.measured for lp in loops]
    bd = (np.stack([lp.tau_max for lp in loops]),
          np.array([lp.drive.delay for lp in loops], dtype=np.int64),
          np.array([lp.bounds.q for lp in loops]), np.array([lp.bounds.tau for lp in loops]),
          np.stack([lp.noise for lp in loops]),
          np.array([lp.drive.seed for lp in loops], dtype=np.int64),
          np.stack([s.resolutions(n) for s in sensors]),
          np.array([int(s.velocity == "difference") for s in sensors], dtype=np.int64),
          np.array([s.filter_coefficient(ctl) for s in sensors]),
          np.stack([lp.inv_speed for lp in loops]), flags, EC, EX)  # fmt: skip
    acc = (np.zeros((B, 3, n)), np.zeros((B, 3)), np.zeros((B, 3, n)), np.zeros((B, 3, n)),
           np.zeros((B, 3)), np.zeros((B, 3)), np.full((B, n), -1, dtype=np.int64),
           np.zeros((B, n + 1)), np.zeros((B, n + 1)), np.full((B, 3), -1.0))  # fmt: skip
    n_tr, N = max(1, len(trace)), (n_steps + 1 if len(trace) else 1)
    k = AD.shape[1]
    tr = (np.zeros((n_tr, N)), *(np.zeros((n_tr, N, n)) for _ in range(5)),
          np.zeros((n_tr, N, k)))  # fmt: skip
    ws = tuple(np.broadcast_to(a, (B, *a.shape)).copy() for a in tpl.workspace(n))  # NaN row too
    status, kdiv = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64)
    pk = loops[0].plant.kernel()
    twins = None
    if engine != "runs":
        twins = lane_twins(kernels[0], first.scenario, n)
        if est is not None:
            twins = "a sensor estimator (the lane engine measures by filtered difference only)"
        if isinstance(twins, str):
            if engine == "lanes":
                raise ValueError(f"this batch cannot run on the lane engine: {twins}")
            twins = None
        else:  # the control tick vectorised too, where the law and nominal model have twins
            twins += tick_twins(cks[0].law, kernels[0][2], layout, (C, LC), n) or ()
    run = batch_loop_for(pk.forward_dynamics(), cks[0].law, kernels[0][2], pk.mass_bias,
                         first.scenario.reference, first.scenario.external, layout,
                         twins, est)  # fmt: skip
    timing, win = tpl.Timing(first.dt, first.ratio, n_steps), btpl.Windows(t_w, settle)
    if twins is None:
        args = (bm, timing, win, bd, G, C, LC, S, LS, AD, acc, tr, slots, ws, status, kdiv)
        _spread(run, args, B, threads, n_steps)
    else:
        args = (bm, timing, win, bd, G, C, LC, S, LS, AD, tr, ws, status, kdiv)
        run_lanes(run, args, acc, slots, lane_chunks(B, threads, n_steps), threads,
                  len(twins) > 3)  # fmt: skip
    traces = {}
    for j, b in enumerate(trace):
        if status[b] == tpl.OK:
            settings = loops[b].settings(type(loops[b].plant).__name__)
            traces[int(b)] = SimulationResult(tr[0][j], tr[1][j], tr[2][j], tr[3][j], tr[4][j],
                                              tr[5][j], tr[6][j], settings)  # fmt: skip
    m = finish(acc, status, n_steps, first.dt)
    return BatchResult(status, kdiv, ws[0], ws[1], ws[2], first.dt, n_steps * first.dt, t_w,
                       settle, m["rms"], m["peak_tau"], m["chattering"], m["effort"],
                       m["settling"], m["saturated"], traces, loops, AD)  # fmt: skip
