"""Print the README's tables from the output folder of a full `fosmc reproduce`.

Run:  fosmc reproduce --out OUT && python tools/readme_tables.py OUT

The tables are the verdicts (claim, verdict, what it depends on), the
convergence of the fair search, and the readings nearest to the paper's RMS;
they are pasted into the README so that its numbers are those of a real run.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from fosmc.experiments.report import md_table


def _short(v: dict) -> str:
    if v["robust"]:
        return f"robust ({len(v['robustness'])} settings)"
    flips = [r for r in v["robustness"] if r["verdict"] != v["verdict"]]
    return "depends on: " + "; ".join(f"{r['setting']} -> {r['verdict']} ({r['measured']})"
                                      for r in flips)  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the output folder of fosmc reproduce")
    out = ap.parse_args().out
    data = json.loads((out / "verdicts.json").read_text())
    if data["quick"]:
        raise SystemExit("this is a --quick run; the README takes a full run")
    rows = [[v["claim"], v["verdict"], v["measured"].split(" (")[0], _short(v)]
            for v in data["verdicts"]]  # fmt: skip
    print(md_table(["claim", "verdict", "measured", "robustness"], rows))
    conv = []
    for case, f in data["fair_search"].items():
        for name, s in f["convergence"].items():
            conv.append([f"Case {case}", name, f"{100 * s['relative']:.2g} %",
                         f"{s['epsilon']:.2g}", f"{f['seconds'][name]:.0f}"])  # fmt: skip
    print(md_table(["case", "controller", "hypervolume growth N -> 2N", "ε (decades)",
                    "search time (s)"], conv))  # fmt: skip
    with open(out / "readings.csv") as fh:
        rd = [r for r in csv.DictReader(fh) if r["distance"] not in ("", "nan")]
    rd.sort(key=lambda r: float(r["distance"]))
    best = []
    for name in ("AFoFxNTSM", "ATDENTSM"):
        mine = [r for r in rd if r["controller"] == name][:4]
        best += [[name, r["initial"], r["horizon"], r["control_dt"], r["window"],
                  *(f"{float(r[f'rms{j}']):.4g}" for j in (1, 2, 3)),
                  f"{math.exp(float(r['distance'])):.3g}x"] for r in mine]  # fmt: skip
    print(md_table(["controller", "initial state", "horizon (s)", "control_dt (s)", "window",
                    "RMS q1", "RMS q2", "RMS q3", "max factor from the paper"], best))  # fmt: skip


if __name__ == "__main__":
    main()
