"""Binding the batch engine's template to kernels, through the loop cache.

As :mod:`fosmc.sim.cache` does for one run, :func:`batch_loop_for` writes a
small module that binds :func:`fosmc.sim._batch_template.run_one` (and the
single run's ``accel`` and ``control_tick`` templates, for the same inlined
numerics) to one set of kernels, and a driver ``run_batch`` that rebuilds
each run's NamedTuples from the batch's arrays (batch first) and runs the runs
``lo`` to ``hi``, with the GIL released, so that threads share a batch
(:func:`fosmc.sim.batch.simulate_batch`). The module is cached on
disk, under the same rules, folder checks and keys as the single-run loops
(only fosmc's own kernels; ``loops-<key>`` of the sources it is compiled
from), or compiled in memory.

``run_one`` is inlined into ``run_batch`` (numba IR), so that the batch loop
is one compiled function, as the single run's loop is. Compiled as a
dispatcher of its own and called, it gave a loop whose AFoFxNTSM torque
differed from the single run's by 3.4e-13 N m once ``run_batch`` was loaded
from numba's cache in a later process (fresh in the first process, it agreed
to the bit): the two compiles did not round alike.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import linecache
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import llvmlite.binding as llvm
from numba.core.compiler_lock import global_compiler_lock

from . import _batch_template, _lane_template, _template, cache
from ._cache_files import guard_cache
from ._cache_key import dependencies, key_of
from ._cache_module import generated_module
from ._generate import _WRAP  # one table of how each role is bound, for both loops
from ._lane_bind import N_ACC, N_TRACE, N_WS, _arrays, _gains_source, _items, _sensing, lane_lines
from .estimators.loop import no_estimator


class BatchLayout(NamedTuple):
    """What the driver is generated for: the gains class and the law's arrays.

    Attributes
    ----------
    gains : type or None
        The gains NamedTuple class (None: a 1-D array of gains).
    const_ndims, state_ndims : tuple of int
        The number of dimensions of each of the law's constant and state
        arrays; a 1-D array is stored padded, (B, longest) with its lengths,
        an n-D one as (B, *shape).
    est_counts : (int, int), default (0, 0)
        The numbers of constant and state arrays of the sensor's estimator
        (:mod:`fosmc.sim.estimators.loop`), each stored (B, *shape) in ``bd[11]``
        and ``bd[12]``; (0, 0) for none.
    """

    gains: type | None
    const_ndims: tuple
    state_ndims: tuple
    est_counts: tuple = (0, 0)


def driver_source(layout: BatchLayout, n_gains: int) -> list[str]:
    """The lines of ``run_batch``, the driver over the runs ``lo`` to ``hi`` of a batch.

    Parameters
    ----------
    layout : BatchLayout
        The controller's data.
    n_gains : int
        The number of gains (fields of ``layout.gains``).

    Returns
    -------
    list of str
    """
    g = _gains_source(layout, n_gains)
    acc, ws, tr = _items("ACC", N_ACC, "b"), _items("W", N_WS, "b"), _items("TR", N_TRACE, "jj")
    return [
        "", "",
        "def run_batch(bm, timing, win, bd, G, C, LC, S, LS, AD, ACC, TR, SLOT, W, STATUS, KDIV,",
        "              lo, hi):",
        "    for b in range(lo, hi):",
        f"        ops = LawOps({_arrays('C', 'LC', layout.const_ndims)}, "
        f"{_arrays('S', 'LS', layout.state_ndims)})",
        f"        ctrl = Control({g}, ops, AD[b])",
        "        models = Models(bm[0][b], bm[1][b], bm[2][b], bm[3][b])",
        "        start = Start(bm[4][b], bm[5][b])",
        "        act = Actuation(bd[0][b], bd[1][b], bd[9][b])",
        "        bounds = Bounds(bd[2][b], bd[3][b])",
        f"        sensing = {_sensing(layout)}",
        f"        acc = Accumulators({acc})",
        "        j = SLOT[b]",
        "        jj = j if j >= 0 else 0",
        f"        trace = Trace(1 if j >= 0 else 0, {tr})",
        f"        ws = Workspace({ws})",
        "        st, k = run_one(models, start, timing, act, bounds, sensing, ctrl, win, acc, "
        "trace, ws)",
        "        STATUS[b] = st",
        "        KDIV[b] = k",
        "",
        "",
        "run_batch = njit(cache={cached}, nogil=True, fastmath=FASTMATH, _nrt=False)(run_batch)",
    ]  # fmt: skip


def source(kernels: dict, layout: BatchLayout, cached: bool, twins: tuple | None = None) -> str:
    """The generated module of a batch loop for ``kernels`` (roles of ``_template.ROLES``).

    Parameters
    ----------
    kernels : dict
        ``{role: kernel}``.
    layout : BatchLayout
        The controller's data.
    cached : bool
        Whether the module is written to the cache folder (the kernels are
        then imported by name).
    twins : tuple of str, optional
        The dotted paths of the lane twins (:data:`fosmc.sim._lane_kernels.LANE_TWINS`)
        of the plant, the disturbance and the reference: the module is then
        the lane engine's (``run_lanes``), not ``run_batch``.

    Returns
    -------
    str
    """
    lines = [
        '"""Generated by fosmc.sim._batch_bind: one compiled batch loop. Do not edit."""',
        "# ruff: noqa",
        "import numpy as np",
        "from numba import njit",
        "from fosmc._inline import inlined, own_nrt",
        "from fosmc.law import LawOps",
        "from fosmc.fractional.compiled import FASTMATH",
        "from fosmc.sim._template import (jit_loop, TickState, NONFINITE, OK, Q_BOUND, TAU_BOUND,",
        "    QDD_ROW,",
        "    Models, Start, Actuation, Bounds, Sensing, Control, Workspace)",
        "from fosmc.sim._batch_template import (Accumulators, Trace, STARTUP, STEADY, SAT_TOL)",
        "from fosmc.sim.normal import NO_SPARE, measurement_noise",
        "from fosmc.sim.actuator import saturate",
    ]  # fmt: skip
    if cached:
        for role, k in kernels.items():
            py = k.py_func
            lines.append(f"from {py.__module__} import {py.__qualname__} as _k_{role}")
        if layout.gains is not None:
            lines.append(f"from {layout.gains.__module__} import {layout.gains.__qualname__} "
                         "as _Gains")  # fmt: skip
    for role in _template.ROLES:
        lines.append(f"_{role} = {_WRAP[role]}(_k_{role})")
    n_gains = 0 if layout.gains is None else len(layout.gains._fields)
    if twins is not None:
        return "\n".join(lines + lane_lines(layout, n_gains, cached, twins))
    for f, binding in (
        (_template.accel, "_accel = njit(inline='always')(accel)"),
        (_template.control_tick, "_tick = njit(inline='always')(control_tick)"),
        (_batch_template._accumulate, "_accumulate = njit(inline='always')(_accumulate)"),
        (_batch_template.run_one, "run_one = njit(inline='always')(run_one)"),
    ):
        lines += ["", "", inspect.getsource(f), binding.format(cached=cached)]
    lines += [x.format(cached=cached) for x in driver_source(layout, n_gains)]
    lines.append("")
    return "\n".join(lines)


def _in_memory(kernels: dict, layout: BatchLayout, twins: tuple | None = None):
    src = source(kernels, layout, cached=False, twins=twins)
    filename = f"<fosmc run_batch {hashlib.sha256(src.encode()).hexdigest()[:16]}>"
    linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
    namespace = {"__name__": cache.IN_MEMORY, **{f"_k_{r}": k for r, k in kernels.items()}}
    if layout.gains is not None:
        namespace["_Gains"] = layout.gains
    exec(compile(src, filename, "exec"), namespace)  # our own generated source
    return namespace["run_batch" if twins is None else "run_lanes"]


def _generated(kernels: dict, layout: BatchLayout, directory: Path, twins: tuple | None = None):
    """Write (once) and import the generated module; its ``run_batch`` (or ``run_lanes``)."""
    src = source(kernels, layout, cached=True, twins=twins)
    modules = {_template.__name__, _batch_template.__name__, "fosmc._inline"}
    if twins is not None:
        modules |= {_lane_template.__name__, "fosmc._lane_math", "fosmc.sim._lane_rng",
                    "fosmc.sim._lane_tick"}  # fmt: skip
        modules |= {path.rsplit(".", 1)[0] for path in twins}
    modules |= {k.py_func.__module__ for k in kernels.values()}
    if layout.gains is not None:
        modules.add(layout.gains.__module__)
    deps = dependencies(modules)
    key = key_of(deps)
    name = f"fosmc_batch_{key}_{hashlib.sha256(src.encode()).hexdigest()[:16]}"
    module = generated_module(
        directory, f"loops-{key}", name, src, deps, "batch loop", cache._warn_once
    )
    if module is None:
        return _in_memory(kernels, layout, twins)
    run = module.run_batch if twins is None else module.run_lanes
    pycache = directory / f"loops-{key}" / "__pycache__"
    guard_cache(run, pycache, cache._warn_once, cache._reason)
    return run


@functools.cache
def batch_loop_for(
    fwd,
    law,
    nominal,
    mass_bias,
    ref,
    ext,
    layout: BatchLayout,
    twins: tuple | None = None,
    est=None,
):
    """The compiled ``run_batch`` for one set of kernels and one controller layout.

    Parameters
    ----------
    fwd, law, nominal, mass_bias, ref, ext : numba dispatchers
        As for :func:`fosmc.sim.cache.loop_for`.
    layout : BatchLayout
        The controller's gains class and arrays.
    twins : tuple of str, optional
        The lane twins of ``fwd``, ``ext`` and ``ref``: the lane engine's driver;
        then, for its vectorised tick, those of ``law`` and ``nominal``
        (:func:`fosmc.sim._lane_tick.tick_twins`).
    est : numba dispatcher, optional
        The sensor's estimator's tick kernel; default none.

    Returns
    -------
    numba dispatcher
        ``run_batch(bm, timing, win, bd, G, C, LC, S, LS, AD, ACC, TR, SLOT, W, STATUS,
        KDIV, lo, hi)``, or with ``twins``, ``run_lanes(bm, timing, win, bd, G, C, LC,
        S, LS, AD, TR, W, STATUS, KDIV, LN, lo)`` (see :mod:`fosmc.sim.batch`).
    """
    est = no_estimator if est is None else est
    kernels = dict(zip(_template.ROLES, (fwd, law, nominal, mass_bias, ref, ext, est),
                       strict=True))  # fmt: skip
    directory = cache.cache_dir()
    ours = all(map(cache._is_fosmc_kernel, kernels.values()))
    if directory is not None and ours and cache._is_fosmc_class(layout.gains):
        try:
            return _generated(kernels, layout, directory, twins)
        except (OSError, RuntimeError) as exc:
            cache._warn_once(("unwritable", str(directory)), f"the loop cache {directory} "
                             f"cannot be used ({cache._reason(exc)}); the batch loop is "
                             "compiled in memory")  # fmt: skip
    return _in_memory(kernels, layout, twins)


# LLVM's loop vectoriser gives up on a loop that needs more than a few run-time checks that
# its arrays do not overlap (numba cannot tell it that they never do). The lane engine's
# plant loop reads ~50 rows of its arrays and writes 3, so it needs ~150; these options let
# it check them, once per loop entry, against ~100 ns of work per lane. They are LLVM's
# global settings: they are raised only while the lane driver compiles, under numba's
# compiler lock (no other function compiles meanwhile), and put back to LLVM's defaults.
_VECTORIZER_OPTIONS = {"runtime-memory-check-threshold": (1000, 8),
                       "vectorize-memory-check-threshold": (1000, 128)}  # fmt: skip


@contextlib.contextmanager
def vectorizing() -> Iterator[None]:
    """Compile inside this block with LLVM's run-time alias-check limits raised (see above)."""
    with global_compiler_lock:
        for name, (value, _) in _VECTORIZER_OPTIONS.items():
            llvm.set_option("", f"-{name}={value}")
        try:
            yield
        finally:
            for name, (_, default) in _VECTORIZER_OPTIONS.items():
                llvm.set_option("", f"-{name}={default}")


def compile_lanes(run, args: tuple) -> None:
    """Compile (or load from the cache) ``run_lanes`` for ``args`` with :func:`vectorizing`."""
    import numba

    sig = tuple(numba.typeof(a) for a in args)
    with vectorizing():
        run.compile(sig)
