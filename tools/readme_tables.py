"""Print the tables of a full `fosmc reproduce` that the README and the site show.

Run:  fosmc reproduce --out OUT && python tools/readme_tables.py OUT

The tables are the verdicts (claim, verdict, what it depends on), the
convergence of the fair search, and the readings nearest to the paper's RMS.
``tools/make_findings.py`` builds the site's findings page and the README's
headline table from the same functions, so that their numbers are those of a
real run. They read the run's JSON (``verdicts.json``, ``report.json``), never
its Markdown.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from fosmc.experiments.report import md_table


def load(out: Path) -> dict:
    """The ``verdicts.json`` of the reproduction in ``out``; a quick run is refused."""
    data = json.loads((Path(out) / "verdicts.json").read_text(encoding="utf-8"))
    if data["quick"]:
        raise SystemExit(f"{out} is a --quick run; the README and the site take a full run")
    return data


def load_report(out: Path) -> dict:
    """The ``report.json`` of the reproduction in ``out`` (its blocks and its tables' numbers)."""
    data = json.loads((Path(out) / "report.json").read_text(encoding="utf-8"))
    if data["quick"]:
        raise SystemExit(f"{out} is a --quick run; the README and the site take a full run")
    return data


def robustness_short(v: dict) -> str:
    """Either "robust (n settings)" or the settings that flip the verdict, with their values."""
    if v["robust"]:
        return f"robust ({len(v['robustness'])} settings)"
    flips = [r for r in v["robustness"] if r["verdict"] != v["verdict"]]
    return "depends on: " + "; ".join(f"{r['setting']} -> {r['verdict']} ({r['measured']})"
                                      for r in flips)  # fmt: skip


def verdict_table(data: dict, robustness: bool = True) -> str:
    """The claims, their verdicts and measured values (and what each depends on)."""
    rows = [[v["claim"], v["verdict"], v["measured"].split(" (")[0]]
            + ([robustness_short(v)] if robustness else []) for v in data["verdicts"]]  # fmt: skip
    header = ["claim", "verdict", "measured"] + (["robustness"] if robustness else [])
    return md_table(header, rows)


def convergence_table(data: dict) -> str:
    """The growth of each front of the fair search from N to 2N trials."""
    conv = []
    for case, f in data["fair_search"].items():
        for name, s in f["convergence"].items():
            conv.append([f"Case {case}", name, f"{100 * s['relative']:.2g} %",
                         f"{s['epsilon']:.2g}", f"{f['seconds'][name]:.0f}"])  # fmt: skip
    return md_table(["case", "controller", "hypervolume growth N -> 2N", "ε (decades)",
                     "search time (s)"], conv)  # fmt: skip


def readings(report: dict) -> list[dict]:
    """The finished readings of a ``report.json``, nearest to the paper's RMS first."""
    rd = [r for r in report["tables"]["readings"] if r["distance"] is not None]
    return sorted(rd, key=lambda r: r["distance"])


def _text(x) -> str:
    """A setting as ``readings.csv`` writes it (a float by its repr)."""
    return repr(x) if isinstance(x, float) else str(x)


def readings_table(report: dict, per_controller: int = 4) -> str:
    """The readings nearest to the paper's RMS rows, ``per_controller`` of each."""
    rd = readings(report)
    best = []
    for name in ("AFoFxNTSM", "ATDENTSM"):
        mine = [r for r in rd if r["controller"] == name][:per_controller]
        best += [[name, r["initial"], _text(r["horizon"]), _text(r["control_dt"]), r["window"],
                  *(f"{x:.4g}" for x in r["rms"]),
                  f"{math.exp(r['distance']):.3g}x"] for r in mine]  # fmt: skip
    return md_table(["controller", "initial state", "horizon (s)", "control_dt (s)", "window",
                     "RMS q1", "RMS q2", "RMS q3", "max factor from the paper"], best)  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    """Print the three tables of the reproduction folder given on the command line.

    A folder that is not that of a finished full ``fosmc reproduce`` is refused
    in one line, exit status 2 (``tools/study_folder.py``).
    """
    import study_folder as sf

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the output folder of fosmc reproduce")
    out = ap.parse_args(argv).out
    needs = {"verdicts.json": ("quick", "verdicts"), "report.json": ("quick", "blocks"),
             "MANIFEST.json": ()}  # fmt: skip
    sf.check_folder(out, "reproduce", needs, "readme_tables")
    with sf.made_from(out, "reproduce", "readme_tables"):
        tables = [verdict_table(load(out)), convergence_table(load(out)),
                  readings_table(load_report(out))]  # fmt: skip
    print("\n".join(tables))


if __name__ == "__main__":
    main()
