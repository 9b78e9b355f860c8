"""``fosmc drive tune`` and ``fosmc drive validate``: the real-drive fronts, then what to deploy.

Wired into :mod:`fosmc.cli` by :func:`add_parser`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "settings", "tune_main", "validate_main"]

QUICK = {"trials": 12, "population": 5, "seeds": 2, "horizon": 3.0}


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``drive`` subcommand (``tune``, ``validate``) to ``subparsers``.

    Parameters
    ----------
    subparsers
        The object of ``ArgumentParser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``fosmc drive``.
    """
    p = subparsers.add_parser("drive", help="fronts tuned on the real drive, and what to deploy")
    sub = p.add_subparsers(dest="drive_command", required=True)
    t = sub.add_parser("tune", help="search every controller on the real drive (resumable)")
    t.add_argument("--out", default="fosmc-drive", help="output folder (default fosmc-drive)")
    t.add_argument("--trials", type=int, help="trials per controller (default 1000)")
    t.add_argument("--seeds", type=int, help="Monte Carlo seeds per trial (default 4)")
    t.add_argument("--population", type=int, help="NSGA-II population (default 50)")
    t.add_argument(
        "--seed",
        type=int,
        help="the search's seed: its samplers' and its Monte "
        "Carlo seeds (default 0; another one repeats the search, for its noise)",
    )
    t.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help="the controllers searched (default all five)",
    )
    t.add_argument(
        "--workers", type=int, default=2, help="processes, each running whole studies (default 2)"
    )
    t.add_argument("--scheduler", help="'serial', 'local' (Dask LocalCluster) or tcp://HOST:PORT")
    t.add_argument("--quick", action="store_true", help="a tiny search, for CI")
    t.add_argument("--restart", action="store_true", help="discard the studies in --out")
    t.add_argument("--quiet", action="store_true", help="no progress lines")
    t.set_defaults(func=tune_main)
    v = sub.add_parser(
        "validate",
        help="held-out validation of the chosen configurations, "
        "the verdicts and the page 'What to deploy'",
    )
    v.add_argument("--fronts", help="a drive_fronts.json of `fosmc drive tune` (default: shipped)")
    v.add_argument("--out", default="fosmc-drive-validate", help="output folder")
    v.add_argument("--seeds", type=int, help="fresh seeds (default 16)")
    v.add_argument(
        "--noise",
        nargs="+",
        metavar="FILE",
        help="drive_fronts.json of the same "
        "search repeated with other --seed: the verdicts' search-noise margins "
        "(default: the shipped repeat, for the shipped fronts)",
    )
    v.add_argument("--no-noise", action="store_true", help="no search-noise margins")
    v.add_argument(
        "--rows",
        metavar="FILE",
        help="a heldout.json of an earlier validation of "
        "the same fronts: write the page from its rows, simulating nothing",
    )
    v.add_argument("--quick", action="store_true", help="2 seeds, 3 s horizon, for CI")
    v.add_argument("--quiet", action="store_true", help="no progress lines")
    v.set_defaults(func=validate_main)
    return p


def _positive(name: str, v: int | None, lo: int) -> None:
    if v is not None and v < lo:
        raise ValueError(f"--{name} must be >= {lo}, got {v}")


def settings(args: argparse.Namespace) -> Any:
    """The search's settings of ``fosmc drive tune``'s arguments.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed (``quick``, ``trials``, ``seeds``, ``population``, ``seed``).

    Returns
    -------
    DriveSettings
        The defaults (or :data:`QUICK`'s), with each option given in their place.
    """
    from .trial import DriveSettings

    changes = dict(QUICK) if args.quick else {}
    changes |= {k: getattr(args, k) for k in ("trials", "seeds", "population", "seed")
                if getattr(args, k) is not None}  # fmt: skip
    return DriveSettings(**changes)


def tune_main(args: argparse.Namespace) -> int:
    """Run ``fosmc drive tune``: write ``drive_fronts.json`` into ``--out``.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed.

    Returns
    -------
    int
        0 on success.
    """
    from ..._io import atomic_write_text, check_output_dir
    from ..runs.ownership import check_study_folder
    from . import space as sp
    from .study import run_search
    from .summary import summarize
    from .verdicts import judge_all

    for k, lo in (("trials", 2), ("seeds", 1), ("population", 2), ("workers", 1), ("seed", 0)):
        _positive(k, getattr(args, k), lo)
    names = tuple(args.controllers or sp.CONTROLLERS)
    for n in names:
        sp.space(n)
    st = settings(args)
    out = Path(args.out)
    check_study_folder(out, "drive-search", restart=args.restart)
    check_output_dir(str(out), "--out")
    remote = args.scheduler not in (None, "serial", "local")
    studies, facts = run_search(
        out,
        st,
        names=names,
        workers=None if remote else args.workers,
        scheduler=args.scheduler,
        quiet=args.quiet,
        restart=args.restart,
    )
    command = (
        "fosmc drive " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        if len(sys.argv) > 2 and sys.argv[1] == "drive"
        else "fosmc drive tune"
    )
    data = summarize(studies, st, facts, command)
    data["verdicts"] = judge_all(studies)
    path = out / "drive_fronts.json"
    atomic_write_text(path, json.dumps(data, indent=1, allow_nan=True) + "\n")
    print(
        f"real-drive search: {len(names)} controllers x {st.trials} trials x {st.seeds} seeds "
        f"in {facts['wall_seconds']:.0f} s; wrote {path}"
    )
    for name, c in data["controllers"].items():
        print(
            f"  {name}: {c['n_feasible']} feasible, front of {len(c['front'])}, "
            f"convergence ε = {c['convergence']['epsilon']:.3g} decades"
        )
    return 0


def validate_main(args: argparse.Namespace) -> int:
    """Run ``fosmc drive validate``: held-out rows, verdicts and the deploy page into ``--out``.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed.

    Returns
    -------
    int
        0 on success.
    """
    from ..._io import atomic_write_text, check_output_dir
    from .figure import fronts_figure
    from .heldout import SEEDS, VARIANTS, Config, baselines, validate
    from .noise import with_noise
    from .report import page
    from .summary import load_fronts, load_heldout, shipped_repeats
    from .trial import DriveSettings

    _positive("seeds", args.seeds, 1)
    data = load_fronts(args.fronts)
    if not args.no_noise:
        if args.noise:
            repeats = [load_fronts(f) for f in args.noise]
        else:  # the shipped repeats are of the shipped search only
            repeats = shipped_repeats() if args.fronts is None else []
        data["verdicts"] = with_noise(data.get("verdicts", []), [data, *repeats])
    s = dict(data["provenance"]["settings"])
    if args.quick:
        s["horizon"] = QUICK["horizon"]
    st = DriveSettings(**s)
    seeds = args.seeds or (2 if args.quick else SEEDS)
    configs = baselines()
    for name, c in data["controllers"].items():
        by_trial: dict[int, list[str]] = {}
        for rule, r in c["chosen"].items():
            if r is not None:
                by_trial.setdefault(r["trial"], []).append(rule)
        for t, rules in by_trial.items():
            params = next(r for r in c["chosen"].values() if r is not None and r["trial"] == t)
            configs.append(Config(f"{name}/{'+'.join(rules)}", name, params["params"]))
    out = Path(args.out)
    check_output_dir(str(out), "--out")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if not args.quiet:
            print(
                f"  held-out: {done}/{total} conditions, {time.perf_counter() - t0:.0f} s",
                flush=True,
            )

    if args.rows is not None:  # the rows of an earlier validation of these fronts
        held = load_heldout(args.rows)
        if held["settings"] != dataclasses.asdict(st):
            raise ValueError(f"{args.rows}: its rows were run with other settings than the "
                             "fronts' (or --quick)")  # fmt: skip
        wanted = {c.key for c in configs}
        if {r["config"] for r in held["rows"]} != wanted:
            raise ValueError(f"{args.rows}: its configurations are not those chosen on the "
                             "fronts")  # fmt: skip
        slim, seeds = held["rows"], held["seeds"]
    else:
        rows = validate(configs, st, seeds=seeds, progress=progress)
        slim = [{k: v for k, v in r.items() if k != "seeds"} for r in rows]
    atomic_write_text(
        out / "heldout.json",
        json.dumps(
            {"settings": dataclasses.asdict(st), "seeds": seeds, "rows": slim},
            indent=1,
            allow_nan=True,
        )
        + "\n",
    )
    atomic_write_text(
        out / "verdicts.json", json.dumps(data.get("verdicts", []), indent=1, allow_nan=True) + "\n"
    )
    (out / "figures").mkdir(exist_ok=True)
    fronts_figure(data, out / "figures" / "drive_fronts.png")
    cmd = "fosmc drive validate" + (" --quick" if args.quick else "")
    atomic_write_text(out / "deploy.md", page(data, slim, seeds, cmd))
    print(
        f"held-out validation: {len(configs)} configurations x {len(VARIANTS)} conditions x "
        f"{seeds} seeds{' (rows read from ' + args.rows + ')' if args.rows else ''} "
        f"in {time.perf_counter() - t0:.0f} s; wrote {out}/deploy.md, heldout.json, "
        "verdicts.json"
    )
    return 0
