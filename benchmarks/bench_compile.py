"""Compile time: numba's inliner with fosmc's patch (fosmc._numba_inline) against without it.

Run:  python benchmarks/bench_compile.py [--quick] [--rounds 3]

Each measurement is a fresh process with empty caches of its own (numba's
and fosmc's loop cache), which imports fosmc and runs the paper's Case 2
(AFoFxNTSM, 0.01 s at dt = control_dt = 1e-4): what a first ``fosmc
simulate`` on a new machine pays. It prints the import, the first run (the
compile of the loop and of every kernel it calls) and, for the loop alone,
numba's own compile time of the loop function. The two settings alternate,
``--rounds`` times each, and the ratio is of the medians, measured in one
run (the machine is shared and noisy).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

CHILD = """
import time
t0 = time.perf_counter()
import fosmc, fosmc._numba_inline as patch
from fosmc import control, robots, scenarios
from fosmc.sim import cache
t1 = time.perf_counter()
loops = []
bind = cache.loop_for
cache.loop_for = lambda *a: loops.append(bind(*a)) or loops[-1]
fosmc.simulate(robots.Puma560(), control.AFoFxNTSM.paper(), scenarios.paper_case(2, 0.01),
               dt=1e-4, control_dt=1e-4)
t2 = time.perf_counter()
loop, = loops
timers = loop.get_metadata(loop.signatures[0])["timers"]
print(int(patch.ACTIVE), t1 - t0, t2 - t1, timers["compiler_lock"])
"""


def once(setting: str) -> list[float]:
    """[patch active, import s, first run s, numba's compile of the loop s], a fresh process."""
    with tempfile.TemporaryDirectory() as tmp:
        os.mkdir(os.path.join(tmp, "numba"), 0o700)
        env = {**os.environ, "FOSMC_NUMBA_INLINE": setting, "FOSMC_CACHE_DIR": "off",
               "NUMBA_CACHE_DIR": os.path.join(tmp, "numba")}  # fmt: skip
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                             text=True, check=True).stdout.split()  # fmt: skip
    return [float(x) for x in out]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="one round")
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    rounds = 1 if a.quick else a.rounds
    rows: dict[str, list[list[float]]] = {"on": [], "off": []}
    for _ in range(rounds):
        for setting in ("on", "off"):
            rows[setting].append(once(setting))
    print("\nA first Case 2 run from empty caches (AFoFxNTSM, AKB PUMA), fresh processes, "
          f"{rounds} round(s), medians (range)")  # fmt: skip
    print("| numba's inliner | patched | import (s) | first run: compile + run (s) | "
          "the loop's compile, numba's timer (s) |")  # fmt: skip
    print("|---|---|---|---|---|")
    med = {}
    for setting, label in (("off", "as numba ships it"), ("on", "fosmc._numba_inline")):
        r = np.array(rows[setting])
        med[setting] = np.median(r, axis=0)
        cells = [f"{np.median(r[:, j]):.1f} ({r[:, j].min():.1f}-{r[:, j].max():.1f})"
                 for j in (1, 2, 3)]  # fmt: skip
        print(f"| {label} | {'yes' if r[0, 0] else 'no'} | " + " | ".join(cells) + " |")
    print(f"patched over unpatched: first run {med['on'][2] / med['off'][2]:.2f}, "
          f"the loop's compile {med['on'][3] / med['off'][3]:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
