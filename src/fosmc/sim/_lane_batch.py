"""The lane engine's side in Python: which batches it takes, its chunks, their arrays.

:func:`lane_twins` says whether a batch can run on the lane engine
(:mod:`fosmc.sim._lane_template`) and with which twins; :func:`lane_chunks`
cuts the batch into chunks of at most :data:`LANE_CHUNK` runs;
:func:`lanes_of` makes a chunk's :class:`~fosmc.sim._lane_template.Lanes`
(the run last) from the batch's run-first arrays and :func:`lanes_back`
stores its accumulators back; :func:`run_lanes` compiles the driver (with
LLVM's alias-check limits raised, :func:`fosmc.sim._batch_bind.vectorizing`)
and runs the chunks on threads.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..scenarios import Scenario
from . import _lane_kernels
from ._batch_bind import compile_lanes
from ._lane_rng import MT_N, mt_seed
from ._lane_template import WT_COUNT, WT_FIRST, WT_PREV, Lanes
from ._lane_tick import tick_lanes_of

__all__ = ["ENGINES", "LANE_CHUNK", "LANE_STEPS_PER_CALL", "lane_chunks", "lane_twins",
           "lanes_back", "lanes_of", "run_lanes"]  # fmt: skip

ENGINES = ("auto", "lanes", "runs")
LANE_CHUNK = 64  # at most this many runs a chunk of the lane engine (a multiple of 8)


def lane_twins(kernels: tuple, scenario: Scenario, n: int) -> tuple | str:
    """The lane twins of the batch's plant, disturbance and reference, or why there are none."""
    roles = (("robot model", kernels[0]), ("disturbance", scenario.external),
             ("reference", scenario.reference))  # fmt: skip
    twins = []
    for what, k in roles:
        twin = _lane_kernels.twin_of(k)
        if twin is None:
            name = getattr(getattr(k, "py_func", k), "__qualname__", repr(k))
            return f"its {what} ({name}) has no lane twin in fosmc.sim._lane_kernels"
        twins.append(twin)
    if n != 3:
        return f"the lane twins are for 3 joints, the robot has {n}"
    return tuple(twins)


LANE_STEPS_PER_CALL = 16_000_000  # run-steps of one chunk: ~2 s, then Ctrl-C is seen


def lane_chunks(B: int, threads: int, n_steps: int = 1) -> list[tuple[int, int]]:
    """The batch's chunks: one a thread, of at most :data:`LANE_CHUNK` runs and
    :data:`LANE_STEPS_PER_CALL` run-steps (but 8 runs), a multiple of 8 runs but the last.

    A run's numbers do not depend on its chunk (:mod:`fosmc.sim._lane_template`).
    """
    size = -(-B // threads)
    cap = max(8, LANE_STEPS_PER_CALL // max(1, n_steps) // 8 * 8)
    size = min(LANE_CHUNK, cap, max(8, -(-size // 8) * 8))
    return [(lo, min(B, lo + size)) for lo in range(0, B, size)]


def lanes_of(bm: tuple, bd: tuple, slots: np.ndarray, lo: int, hi: int) -> Lanes:
    """The chunk [lo, hi) of the batch's run-first arrays as :class:`Lanes` (run last)."""
    W, n = hi - lo, bm[4].shape[1]

    def rows(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a[lo:hi].T, dtype=float)

    def z(*shape: int) -> np.ndarray:
        return np.zeros((*shape, W))

    wt = np.zeros((3, 3))
    wt[:, WT_PREV] = -1.0
    MT, IDX = np.zeros((W, MT_N), dtype=np.uint64), np.zeros(W, dtype=np.int64)
    for ln in range(W):  # as run_one's np.random.seed(sensing.seed)
        mt_seed(MT, IDX, ln, int(bd[5][lo + ln]))
    return Lanes(rows(bm[0]), rows(bm[3]), rows(bm[2]), rows(bm[4]), rows(bm[5]), z(n),
                 z(n), z(n), z(n), z(n), z(n), z(4, n), z(4, n), rows(bd[0]),
                 np.ascontiguousarray(bd[2][lo:hi], dtype=float),
                 np.ascontiguousarray(bd[3][lo:hi], dtype=float),
                 np.ones(W, dtype=np.int64), np.zeros(W, dtype=np.int64),
                 np.ascontiguousarray(slots[lo:hi]), z(3, n), z(3, n), z(3, n), z(3),
                 np.full((n, W), -1, dtype=np.int64), z(n + 1), z(n + 1), z(), z(),
                 wt, MT, IDX, z(2))  # fmt: skip


def lanes_back(L: Lanes, acc: tuple, lo: int, hi: int) -> None:
    """Store a chunk's accumulators in the batch's run-first ``acc`` (``Accumulators``)."""
    sse, count, peak, tv, tfirst, effort, last_above, saturated, prev, tprev = acc
    sse[lo:hi] = L.sse.transpose(2, 0, 1)
    peak[lo:hi] = L.peak.transpose(2, 0, 1)
    tv[lo:hi] = L.tv.transpose(2, 0, 1)
    effort[lo:hi] = L.effort.T
    last_above[lo:hi] = L.last_above.T
    saturated[lo:hi] = L.saturated.T
    prev[lo:hi] = L.prev.T
    count[lo:hi] = L.wt[:, WT_COUNT]
    tfirst[lo:hi] = L.wt[:, WT_FIRST]
    tprev[lo:hi] = L.wt[:, WT_PREV]


def run_lanes(run, args: tuple, acc: tuple, slots: np.ndarray, chunks: list, threads: int,
              vectorised: bool = False):  # fmt: skip
    """Run the lane engine's chunks on ``threads`` threads (compiled once, first).

    ``vectorised``: the driver's control tick is the vectorised one
    (:mod:`fosmc.sim._lane_tick`), whose arrays are packed per chunk.
    """
    bm, bd = args[0], args[3]

    def arrays(lo: int, hi: int) -> tuple:
        L = lanes_of(bm, bd, slots, lo, hi)
        T, SO = tick_lanes_of(bm, bd, *args[4:10], lo, hi, vectorised)
        return L, (tuple(L), tuple(T), tuple(SO), lo)

    def one(lo: int, hi: int) -> None:
        L, chunk = arrays(lo, hi)
        run(*args, *chunk)
        lanes_back(L, acc, lo, hi)

    lo, hi = chunks[0]
    compile_lanes(run, (*args, *arrays(lo, hi)[1]))
    if threads == 1 or len(chunks) == 1:
        for lo, hi in chunks:
            one(lo, hi)
        return
    pool = ThreadPoolExecutor(max_workers=threads)
    try:
        for f in [pool.submit(one, lo, hi) for lo, hi in chunks]:
            f.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
