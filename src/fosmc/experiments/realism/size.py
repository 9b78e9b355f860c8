"""How big a realism study is, and whether it fits: checked before its plan is built.

A plan of ``seeds`` replicates of every random condition for every controller
grows as their product; ``--seeds 1e9`` would build ~7e10 run specs (hours of
silence, then memory exhausted). :func:`check_size` counts the runs without
building them and refuses a study whose plan would not fit in memory or whose
run files would not fit on the output's disk.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from ...sim.memory import format_bytes, memory_limit
from . import conditions as cd

__all__ = ["RUN_FILE_BYTES", "SPEC_BYTES", "check_size", "n_runs"]

# Memory per planned run: its RunSpec (measured: 200 B) and its entries in the runner's
# tables (the pending list, the scan of finished runs), rounded up.
SPEC_BYTES = 1_000
# Disk per run: its run file (1.4 kB of JSON) in a file-system block.
RUN_FILE_BYTES = 4_096


def n_runs(conds: list[cd.Condition], n_entries: int, seeds: int) -> int:
    """The runs of a plan (:func:`fosmc.experiments.realism.runner.plan`), counted.

    Parameters
    ----------
    conds : list of Condition
        The study's conditions.
    n_entries : int
        Its controllers.
    seeds : int
        Replicates of each random condition.

    Returns
    -------
    int
    """
    return sum(seeds if c.random else 1 for c in conds) * n_entries


def _disk_free(out: Path) -> int | None:
    """Free bytes on the file system that would hold ``out`` (None if it cannot be read)."""
    p = Path(out).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return shutil.disk_usage(p).free
    except OSError:
        return None


def check_size(conds: list[cd.Condition], n_entries: int, seeds: int, out: Path) -> int:
    """Refuse a study whose plan would not fit in memory, or its run files on disk.

    Parameters
    ----------
    conds, n_entries, seeds
        As for :func:`n_runs`.
    out : path
        The output folder (it need not exist).

    Returns
    -------
    int
        The number of runs.

    Raises
    ------
    ValueError
        Naming the runs, the bytes needed, the limit, and the most seeds that fit.
    """
    n = n_runs(conds, n_entries, seeds)
    random_runs = sum(1 for c in conds if c.random) * n_entries
    fixed = n - seeds * random_runs
    checks = [(SPEC_BYTES, *memory_limit(), "in memory")]
    free = _disk_free(out)
    if free is not None:
        checks.append((RUN_FILE_BYTES, free, f"free on the disk of {out}", "for its run files"))
    for per_run, limit, source, *where in checks:
        need = n * per_run
        if need > limit:
            most = max(0, (limit // per_run - fixed) // random_runs) if random_runs else 0
            raise ValueError(
                f"seeds = {seeds} makes {n:.3g} runs, which need about {format_bytes(need)} "
                f"{where[0] if where else 'in memory'}, more than the {format_bytes(limit)} "
                f"({source}); at most {most} seeds fit"
            )
    return n
