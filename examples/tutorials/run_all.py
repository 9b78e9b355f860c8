"""Run every tutorial and keep what it prints, and its figures, for the site's pages.

Run:  python examples/tutorials/run_all.py [--quick] [--docs DIR]

Each script runs in a fresh interpreter from the repository's root, with its
output folder in a temporary directory; what it prints goes to
``DIR/<name>.txt`` (default ``docs/tutorials/output``), which the tutorial's
page shows under the script, and the figures listed in :data:`FIGURES` are
copied beside it. The run times are printed at the end. ``--quick`` runs the
quick settings, as CI does (``tests/test_tutorials.py``); the pages show a
full run.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
# In the order of the site's pages.
TUTORIALS = (
    "simulate", "compare", "urdf_robot", "own_controller", "monte_carlo", "tuning", "own_study",
    "real_drive",
)  # fmt: skip
# The figures each page shows: the file in the script's output folder -> its name on the site.
FIGURES = {
    "simulate": {"simulate_error.png": "simulate_error.png"},
    "compare": {"compare_case2_error.png": "compare_error.png"},
    "tuning": {"tune/history.png": "tuning_history.png"},
}


def run(name: str, quick: bool, out: Path) -> tuple[str, float]:
    """Run the tutorial ``name`` into ``out``; return what it printed and its wall time, s."""
    cmd = [sys.executable, str(HERE / f"{name}.py"), "--out", str(out)] + (["--quick"] * quick)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=3600)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{name}.py failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return proc.stdout, seconds


def main() -> None:
    """Run the tutorials and write their outputs."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick settings (CI's)")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "tutorials" / "output")
    ap.add_argument("names", nargs="*", default=TUTORIALS, help="only these tutorials")
    args = ap.parse_args()
    args.docs.mkdir(parents=True, exist_ok=True)
    times = {}
    with tempfile.TemporaryDirectory(prefix="fosmc-tutorials-") as tmp:
        for name in args.names:
            out = Path(tmp) / name
            text, times[name] = run(name, args.quick, out)
            (args.docs / f"{name}.txt").write_text(text, encoding="utf-8")
            for src, dest in FIGURES.get(name, {}).items():
                shutil.copyfile(out / src, args.docs / dest)
            print(f"{name}.py: {times[name]:.1f} s", flush=True)
    print(f"{'quick' if args.quick else 'full'} settings, {sum(times.values()):.0f} s in all")


if __name__ == "__main__":
    main()
