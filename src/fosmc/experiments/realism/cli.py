"""``fosmc realism [--quick] [--out DIR] [--scheduler ...] [--workers N] [--engine E] ...``.

Wired into :mod:`fosmc.cli` by :func:`add_parser`; :func:`main` runs it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

__all__ = ["add_parser", "main"]

DEFAULT_OUT, QUICK_OUT = "fosmc-realism", "fosmc-realism-quick"


#: fosmc.sim.many.ENGINES, spelled out so that building the parser imports no simulator
ENGINES = ("simulate", "runs", "auto", "lanes")


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``realism`` subcommand to ``subparsers``; return its parser.

    Parameters
    ----------
    subparsers
        The object of ``ArgumentParser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``fosmc realism``.
    """
    p = subparsers.add_parser("realism", help="do the paper's claims survive a real PUMA 560?")
    p.add_argument("--quick", action="store_true", help="short horizon, coarse step, 2 seeds "
                   "(for CI; marked quick in every output)")  # fmt: skip
    p.add_argument("--out", help=f"output folder (default {DEFAULT_OUT}, or {QUICK_OUT} with "
                   "--quick)")  # fmt: skip
    p.add_argument("--scheduler", help="'serial', 'local' (Dask LocalCluster) or "
                   "tcp://HOST:PORT (default: a process pool)")  # fmt: skip
    p.add_argument("--workers", type=int, help="processes (default: all cores)")
    p.add_argument("--seeds", type=int, help="seeds per random condition (default 8, 2 quick)")
    p.add_argument("--restart", action="store_true", help="discard the runs in --out and "
                   "start over")  # fmt: skip
    p.add_argument("--engine", choices=ENGINES, default="simulate",  # simulate_many's
                   help="the loop of each task's runs: 'simulate' (default; the page's numbers "
                        "to the bit) or 'lanes'/'auto' (the vectorised batch engine, faster, "
                        "to rounding)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
    return p


def _settings(args: argparse.Namespace):
    from .study import RealismSettings

    changes = {} if args.seeds is None else {"seeds": args.seeds}
    changes["engine"] = args.engine
    return RealismSettings.quick(**changes) if args.quick else RealismSettings(**changes)


def _check(args: argparse.Namespace) -> None:
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.seeds is not None and args.seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {args.seeds}")
    remote = args.scheduler not in (None, "serial", "local")
    if remote and args.workers is not None:
        raise ValueError("--workers does not apply with --scheduler ADDRESS: the cluster's "
                         "workers are its own")  # fmt: skip
    if remote and not str(args.scheduler).startswith("tcp://"):
        raise ValueError(f"--scheduler must be 'serial', 'local' or tcp://HOST:PORT, got "
                         f"{args.scheduler!r}")  # fmt: skip


def main(args: argparse.Namespace) -> int:
    """Run ``fosmc realism``; print where the report is and the verdicts in the combined condition.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed by the parser of :func:`add_parser`.

    Returns
    -------
    int
        0 on success (errors are raised: ``fosmc.cli.main`` reports them on one line).
    """
    from ..._extras import require
    from ..._io import check_output_dir
    from ..runs.ownership import check_own_folder
    from .size import check_size
    from .study import RECORD, SUBFOLDERS, run_study

    _check(args)
    if args.scheduler not in (None, "serial"):
        require("distributed", "dist", f"scheduler {args.scheduler!r} (Dask)")
    out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    check_own_folder(Path(out), "realism", record=RECORD, subfolders=SUBFOLDERS)  # before mkdir
    st = _settings(args)
    check_size(st.selected_conditions(), len(st.selected_entries()), st.seeds, Path(out))
    check_output_dir(out, "--out")
    from ..._progress import Progress  # the bar of fosmc sweep and tune

    bar = Progress("fosmc realism", "run", args.quiet)
    t0 = time.perf_counter()
    try:
        result = run_study(out, st, scheduler=args.scheduler, workers=args.workers,
                           restart=args.restart, progress=bar.update,
                           log=lambda m: print(m, file=sys.stderr, flush=True))  # fmt: skip
    finally:
        bar.close()
    c = result["counts"]
    print(f"{'quick ' if st.is_quick else ''}realism study: {c['total']} runs, {c['executed']} "
          f"simulated now, {c['done_before']} already done, in {time.perf_counter() - t0:.0f} s; "
          f"wrote {out}/realism.md, realism.html, realism.json")  # fmt: skip
    if c["skipped"]:
        print(f"{len(c['skipped'])} run(s) not made: {c['skipped'][0][1]}: {c['skipped'][0][2]}")
    key = "realistic" if "realistic" in result["cells"] else next(iter(result["cells"]))
    for v in result["verdicts"]:
        p = v["per_condition"][key]
        print(f"- {p['verdict']} under {key}: {v['claim']}\n    {p['why']}")
    return 0
