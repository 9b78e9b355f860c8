"""The runtime's cost per control period: from Python, and inside a user's njit loop.

Run:  python benchmarks/bench_runtime.py [--quick]

AFoFxNTSM on the AKB PUMA 560 (3 joints), control_dt = 1e-3. Where the time
goes is shown by peers measured in the same run: a numba call from Python with
the same 19 array arguments and no work (the dispatcher's cost), the same tick
called through its TickState from Python (which unboxes the nested tuples),
and the compiled simulator's loop per tick at dt = control_dt = 1e-4 over
20 s (tick plus one RK4 step of the plant, and the recording).

The cost of the tick's memory-safety check (issue 27: every array of the
state is checked against its record once per call) is measured against a
peer compiled in the same run from the same generated source without it: the
tick as it was before the check, in a njit loop and behind a copy of the
``step`` of before (``--quick`` for CI: fewer calls).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from numba import njit

import fosmc
from fosmc import control, robots, scenarios
from fosmc.sim import _generate
from fosmc.sim import cache as loop_cache


def per_call(fn, n: int, repeat: int = 5) -> float:
    """Best time per call of ``fn()`` over ``repeat`` rounds of ``n`` calls, in µs."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


@njit
def _noop(*args):
    return 0


_CHECK = "    if not _state_ok(st):\n        return BAD_STATE\n"
_COUNT = "    st.meta[0] += 1\n"


def unchecked_tick(rt):
    """The runtime's tick compiled from the same source without the state check (as before)."""
    law, nominal = rt._kernels
    src = _generate.source({"law": law, "nominal": nominal}, cached=False, layout=rt._layout)
    assert _CHECK in src and _COUNT in src
    src = src.replace(_CHECK, "").replace(_COUNT, "")
    namespace = {"__name__": loop_cache.IN_MEMORY, "_k_law": law, "_k_nominal": nominal}
    if rt._layout.gains is not None:
        namespace["_Gains"] = rt._layout.gains
    exec(compile(src, "<unchecked tick>", "exec"), namespace)
    return namespace["tick"], namespace["step"]


def old_step(rt, step):
    """``Runtime.step`` as it was before issue 27 (out= only), around ``step``."""
    st, args0, shape = rt._st, rt._args, (rt.n_dof,)

    def call(q, qd, qr, qdr, qddr, out):
        if out is not None and not (type(out) is np.ndarray and out.dtype.char == "d"
                                    and out.shape == shape):  # fmt: skip
            raise ValueError("out")
        status = step(*args0, q, qd, qr, qdr, qddr)
        if status != 0:
            raise ValueError(status)
        if not rt._warned and 1 * rt.control_dt > rt.horizon * (1 + 1e-9):
            pass
        out[...] = st.tau
        return out

    return call


def alternating(fns, n: int, rounds: int = 7) -> list[float]:
    """Best µs per call of each of ``fns``, measured in alternating rounds (fair under load)."""
    best = [np.inf] * len(fns)
    for _ in range(rounds):
        for i, fn in enumerate(fns):
            best[i] = min(best[i], per_call(fn, n, repeat=1))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer calls")
    n = 20_000 if ap.parse_args().quick else 200_000
    robot, ctrl = robots.Puma560(), control.AFoFxNTSM.paper()
    rt = ctrl.runtime(robot, control_dt=1e-3, horizon=20.0)  # the SOE memory of a 20 s run
    warnings.simplefilter("ignore", RuntimeWarning)  # the calls run past 20 s of control time
    q, z, out = np.full(3, -0.2), np.zeros(3), np.zeros(3)
    rt.step(q, z, z, z, z, out=out)
    t_step = per_call(lambda: rt.step(q, z, z, z, z, out=out), n)
    t_alloc = per_call(lambda: rt.step(q, z, z, z, z), n)
    args = (*rt._args, q, z, z, z, z)
    _noop(*args)
    t_noop = per_call(lambda: _noop(*args), n)
    kernel, st = rt.kernel, rt.state
    kernel(st, q, z, z, z, z)
    t_boxed = per_call(lambda: kernel(st, q, z, z, z, z), n // 10)

    @njit
    def loop(st, q, z, steps):
        s = 0
        for _ in range(steps):
            s += kernel(st, q, z, z, z, z)
        return s

    loop(st, q, z, 10)
    t0 = time.perf_counter()
    loop(st, q, z, n * 5)
    t_njit = (time.perf_counter() - t0) / (n * 5) * 1e6
    peer_tick, peer_step = unchecked_tick(rt)
    before = old_step(rt, peer_step)
    before(q, z, z, z, z, out)
    t_new, t_old = alternating([lambda: rt.step(q, z, z, z, z, out=out),
                                lambda: before(q, z, z, z, z, out)], n // 4)  # fmt: skip

    @njit
    def peer_loop(st, q, z, steps):
        s = 0
        for _ in range(steps):
            s += peer_tick(st, q, z, z, z, z)
        return s

    peer_loop(st, q, z, 10)
    k_new, k_old = [], []
    for _ in range(5):  # alternating rounds
        for fn, acc in ((loop, k_new), (peer_loop, k_old)):
            t0 = time.perf_counter()
            fn(st, q, z, n)
            acc.append((time.perf_counter() - t0) / n * 1e6)
    k_new, k_old = min(k_new), min(k_old)
    sc = scenarios.paper_case(2, 20.0)
    fosmc.simulate(robot, ctrl, sc.replace(horizon=0.01), dt=1e-4, control_dt=1e-4)
    t0 = time.perf_counter()
    fosmc.simulate(robot, ctrl, sc, dt=1e-4, control_dt=1e-4)
    t_sim = (time.perf_counter() - t0) / 200_000 * 1e6
    print("\n### Runtime, AFoFxNTSM on the AKB PUMA 560, one control period\n")
    print("| call | µs per period | ratio to the simulator's loop per tick |")
    print("|---|---|---|")
    rows = [
        ("`rt.step(..., out=buf)` from Python", t_step),
        ("`rt.step(...)` from Python (allocates its output)", t_alloc),
        ("`rt.kernel(rt.state, ...)` inside a user's `@njit` loop", t_njit),
        ("peer: a numba no-op called from Python with the same 19 arrays", t_noop),
        ("peer: `rt.kernel(rt.state, ...)` called from Python (unboxes a TickState)", t_boxed),
        ("peer: `fosmc.simulate` per tick at dt = control_dt (tick + one RK4 step)", t_sim),
    ]
    for name, t in rows:
        print(f"| {name} | {t:.3f} | {t / t_sim:.2f} |")
    print("\n### The state check of the tick (issue 27), against the tick without it\n")
    print("| call | with the check, µs | without (as before), µs | ratio |")
    print("|---|---|---|---|")
    print(f"| `rt.step(..., out=buf)` from Python | {t_new:.3f} | {t_old:.3f} | "
          f"{t_new / t_old:.3f} |")  # fmt: skip
    print(f"| the tick in a user's `@njit` loop | {k_new:.4f} | {k_old:.4f} | "
          f"{k_new / k_old:.3f} |")  # fmt: skip
    print(
        f"\nof `step`: {t_noop:.2f} µs is numba's dispatch of 19 arrays, "
        f"{t_njit:.2f} µs the tick itself, the rest ({max(t_step - t_noop - t_njit, 0):.2f} "
        "µs) Python: the call, the status test and the bookkeeping."
    )


if __name__ == "__main__":
    main()
