"""The generated drivers' lines: the pieces shared with ``run_batch``, and the lane engine's.

:mod:`fosmc.sim._batch_bind` writes one module per batch loop; this module
holds the lines that rebuild a run's NamedTuples from the batch's arrays
(shared by ``run_batch`` and the lane engine's run-by-run tick) and the
lane engine's part (:func:`lane_lines`): its template functions, its twins,
and ``_ticks``, the control tick of a chunk, either run by run or vectorised
(:mod:`fosmc.sim._lane_tick`), as :func:`fosmc.sim._lane_tick.tick_twins`
decided when the batch was bound.
"""

from __future__ import annotations

import inspect

from ..fractional.compiled import SoeLanes
from . import _batch_template, _lane_template, _lane_tick, _template

N_ACC = len(_batch_template.Accumulators._fields)
N_WS = len(_template.Workspace._fields)
N_TRACE = len(_batch_template.Trace._fields) - 1
LANE_ROLES = ("fwd_lane", "ext_lane", "ref_lanes")  # the names the lane template calls
TICK_ROLES = ("law_lanes", "nominal_lane")  # and those the vectorised tick calls


def _sensing(layout) -> str:
    """The ``Sensing`` of run b, its estimator's arrays taken from ``bd[11]`` and ``bd[12]``."""

    def tup(k: int, count: int) -> str:
        return "(" + "".join(f"bd[{k}][{j}][b], " for j in range(count)).rstrip() + ")"

    nc, nx = layout.est_counts
    return (f"Sensing(bd[4][b], bd[5][b], bd[6][b], bd[7][b], bd[8][b], bd[10][b], "
            f"{tup(11, nc)}, {tup(12, nx)})")  # fmt: skip


def _arrays(name: str, lens: str, ndims: tuple) -> str:
    parts = [f"{name}[{j}][b, :{lens}[b, {j}]]" if d == 1 else f"{name}[{j}][b]"
             for j, d in enumerate(ndims)]  # fmt: skip
    return "(" + "".join(p + ", " for p in parts).rstrip() + ")"


def _gains_source(layout, n_gains: int) -> str:
    """Run b's gains in the generated driver: a row of G, or its NamedTuple."""
    if layout.gains is None:
        return "G[b]"
    return "_Gains(" + ", ".join(f"G[b, {i}]" for i in range(n_gains)) + ")"


def _items(name: str, count: int, index: str) -> str:
    """``name[0][index], ..., name[count - 1][index]``: one run's arrays of a tuple of arrays."""
    return ", ".join(f"{name}[{i}][{index}]" for i in range(count))


def _ops_line(layout) -> str:
    return (f"    ops = LawOps({_arrays('C', 'LC', layout.const_ndims)}, "
            f"{_arrays('S', 'LS', layout.state_ndims)})")  # fmt: skip


def lane_driver_source(layout, n_gains: int, vectorised: bool = False) -> list[str]:
    """The lines of ``_ticks`` and ``run_lanes``, the lane engine's driver of a chunk.

    ``_ticks`` runs the control tick of every live lane: run by run through
    ``_lane_tick``, which rebuilds run b's NamedTuples (as ``run_batch`` does)
    for :func:`fosmc.sim._lane_template.lane_tick`, or, if ``vectorised``, all
    at once (:func:`fosmc.sim._lane_tick.vec_tick`, the gains a NamedTuple of
    (W,) rows). ``run_lanes`` runs the chunk's
    :class:`~fosmc.sim._lane_template.Lanes` from run ``lo`` on.

    Parameters
    ----------
    layout : BatchLayout
        The controller's data.
    n_gains : int
        The number of gains (fields of ``layout.gains``).
    vectorised : bool, default False
        Whether the tick is the vectorised one.

    Returns
    -------
    list of str
    """
    g, ws = _gains_source(layout, n_gains), _items("W", N_WS, "b")

    def fields(name: str, cls) -> str:
        return ", ".join(f"{name}[{i}]" for i in range(len(cls._fields)))

    if vectorised:
        rows = ", ".join(f"T.G[{i}]" for i in range(n_gains))
        ticks = [f"    g = _Gains({rows})",
                 "    vec_tick(bd, AD, W, L, T, SO, g, lo, first, period)"]  # fmt: skip
    else:
        ticks = ["    for ln in range(L.Q.shape[1]):",
                 "        if L.alive[ln]:",
                 "            _lane_tick(bm, bd, G, C, LC, S, LS, AD, W, L, lo + ln, ln, first, "
                 "period)"]  # fmt: skip
    return [
        "", "",
        "def _lane_tick(bm, bd, G, C, LC, S, LS, AD, W, L, b, l, first, period):",
        _ops_line(layout),
        f"    ws = Workspace({ws})",
        f"    tick = TickState(bm[1][b], {g}, ops, AD[b], ws.Mn, ws.hn, ws.cmd, ws.s, "
        "ws.scratch, ws.meta)",
        "    act = Actuation(bd[0][b], bd[1][b], bd[9][b])",
        f"    sensing = {_sensing(layout)}",
        "    lane_tick(tick, sensing, act, L, l, first, period, ws)",
        "",
        "",
        "_lane_tick = njit(inline='always')(_lane_tick)",
        "",
        "",
        "def _ticks(bm, bd, G, C, LC, S, LS, AD, W, L, T, SO, lo, first, period):",
        *ticks,
        "",
        "",
        "_ticks = njit(inline='always')(_ticks)",
        "",
        "",
        "def run_lanes(bm, timing, win, bd, G, C, LC, S, LS, AD, TR, W, STATUS, KDIV, LN, TN, SN,",
        "              lo):",
        f"    L = Lanes({fields('LN', _lane_template.Lanes)})",
        f"    T = TickLanes({fields('TN', _lane_tick.TickLanes)})",
        f"    SO = SoeLanes({fields('SN', SoeLanes)})",
        "    lanes_loop(bm, timing, win, bd, G, C, LC, S, LS, AD, TR, W, STATUS, KDIV, L, T, SO,",
        "               lo)",
        "",
        "",
        "run_lanes = njit(cache={cached}, nogil=True, fastmath=FASTMATH, _nrt=False,",
        "                 error_model='numpy')(run_lanes)",
    ]  # fmt: skip


# The lane template's functions: the loops over the lanes are compiled on their own, with
# LANE_FASTMATH (contraction only, no reassociation), so that a run rounds alike in the
# vector body and in the scalar remainder of a loop, whatever the runs around it; the
# rest (run by run) is inlined into the driver, with the single run's FASTMATH.
_LANE_LOOPS = (_lane_template.accel_lanes, _lane_template.rk4_lanes,
               _lane_template.accumulate_lanes, _lane_template._flag_violations)  # fmt: skip
_LANE_FUNCTIONS = (*_LANE_LOOPS, _lane_template.lane_tick, _lane_template._first_violation,
                   _lane_template._stop, _lane_template._record,
                   _lane_template.lanes_loop)  # fmt: skip
# The vectorised tick's: its loops over the lanes likewise, the noise's draws (run by run)
# and the tick itself inlined.
_TICK_LOOPS = (_lane_tick.sense_lanes, _lane_tick.nominal_lanes, _lane_tick.law_lanes,
               _lane_tick.actuate_lanes)  # fmt: skip
_TICK_FUNCTIONS = (*_TICK_LOOPS, _lane_tick.draw_lanes, _lane_tick.vec_tick)


def lane_lines(layout, n_gains: int, cached: bool, twins: tuple) -> list[str]:
    """The lane engine's lines of the generated module, after its common imports.

    Parameters
    ----------
    layout : BatchLayout
        The controller's data.
    n_gains : int
        The number of gains.
    cached : bool
        Whether the module is written to the cache folder.
    twins : tuple of str
        The dotted paths of the twins of the plant, the disturbance and the
        reference, then, for the vectorised tick, of the law and of the nominal
        model (:data:`LANE_ROLES`, :data:`TICK_ROLES`).

    Returns
    -------
    list of str
    """
    vectorised = len(twins) > len(LANE_ROLES)
    lines = ["from fosmc.sim._lane_template import Lanes, WS_Q, WS_QD, WS_TAU, WS_S, "
             "WT_COUNT, WT_FIRST, WT_PREV, LANE_FASTMATH",
             "from fosmc.sim._lane_tick import TickLanes",
             "from fosmc.fractional.compiled import SoeLanes",
             "from fosmc.sim._lane_rng import lane_measurement_noise"]  # fmt: skip
    for path, role in zip(twins, LANE_ROLES + TICK_ROLES[: len(twins) - 3], strict=True):
        module, name = path.rsplit(".", 1)
        lines.append(f"from {module} import {name} as _{role}")
    lines += ["", "", inspect.getsource(_template.control_tick),
              "_tick = njit(inline='always')(control_tick)"]  # fmt: skip
    loops = _LANE_LOOPS + (_TICK_LOOPS if vectorised else ())
    for f in _LANE_FUNCTIONS + (_TICK_FUNCTIONS if vectorised else ()):
        jit = (
            "njit(fastmath=LANE_FASTMATH, error_model='numpy', nogil=True, _nrt=False, "
            f"cache={cached})"
            if f in loops
            else "njit(inline='always')"
        )
        lines += ["", "", inspect.getsource(f), f"{f.__name__} = {jit}({f.__name__})"]
    lines += [x.format(cached=cached) for x in lane_driver_source(layout, n_gains, vectorised)]
    lines.append("")
    return lines
