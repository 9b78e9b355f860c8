"""Time the same code in this checkout and in a git revision: fresh processes, alternated.

The machine is shared, so only a ratio measured in one run means anything: each
round runs one fresh process per tree (its ``src`` on ``PYTHONPATH``, its own
loop cache), in turn, and the timings of all rounds are returned.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def alternate(rev: str, code: str, rounds: int) -> dict[str, list[float]]:
    """Run ``code`` (it prints seconds on its last line) per tree, ``rounds`` times each.

    Parameters
    ----------
    rev : str
        The git revision to compare with (extracted with ``git archive``).
    code : str
        A Python program; its last printed line is a number of seconds.
    rounds : int
        Alternating rounds.

    Returns
    -------
    dict
        ``{"this checkout": [s, ...], rev: [s, ...]}``.
    """
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "-C", str(HERE), "archive", rev], capture_output=True,
                                 check=True).stdout  # fmt: skip
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        trees = {"this checkout": HERE / "src", rev: Path(tmp) / "src"}
        times: dict[str, list[float]] = {k: [] for k in trees}
        for _ in range(rounds):
            for i, (name, src) in enumerate(trees.items()):
                env = {**os.environ, "PYTHONPATH": str(src),
                       "FOSMC_CACHE_DIR": os.path.join(tmp, f"cache-{i}")}  # fmt: skip
                out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                     text=True, check=True, env=env)  # fmt: skip
                times[name].append(float(out.stdout.strip().splitlines()[-1]))
    return times
