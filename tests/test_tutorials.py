"""The tutorials run, in quick mode, as the scripts that the site's pages show.

Each script of ``examples/tutorials`` runs in a fresh interpreter with
``--quick`` (what ``FOSMC_TUTORIAL_QUICK=1`` also selects), and prints what its
page says it prints. Each page includes its script and the output of a full
run (``examples/tutorials/run_all.py``), and both files exist (``mkdocs build
--strict`` fails on a missing snippet as well).

Quick-mode wall times on 2 shared cores, from an empty loop cache: simulate
12 s, compare 24 s (three controllers, each loop compiled), urdf_robot 8 s,
own_controller 7 s, monte_carlo 18 s, tuning 3 s; with the loops cached, as
after the rest of the suite, 2-12 s each. None is marked slow.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests._tiers import slow_unless

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = ROOT / "examples" / "tutorials"
PAGES = ROOT / "docs" / "tutorials"
OUTPUT = PAGES / "output"

# What each tutorial must print in quick mode (a regular expression per line that must be
# there); the first must be in the page's full run too.
EXPECTED = {
    "simulate": [r"RMS error per joint, whole run", r"fixed-time bounds: T1 = 1\.029 s",
                 r"saved and loaded afofxntsm_case2\.npz: same q: True"],
    "compare": [r"\| AFoFxNTSM \|", r"\| ATDENTSM \|", r"wrote compare_case2\.csv",
                r"a gain out of its range is refused: alpha must lie in \(0, 1\)"],
    "urdf_robot": [r"max \|dM\| = \d\.\de-1[3-6]", r"with the wrist locked at 0: 3 joints",
                   r"URDFError: two_link_arm\.urdf: unknown joint 'wrist'"],
    "own_controller": [r"registered: .*SuperTwisting", r"\| SuperTwisting \|.*\| ok \|",
                       r"a bad gain is refused: k2 must lie in \(0, inf\)",
                       r"runtime step at t = 0: tau ="],
    "monte_carlo": [r"runs of AFoFxNTSM", r"every number the same, run for run: True",
                    r"^4 runs: 4 ok, 0 failed"],
    "tuning": [r"trials in tune/tune\.db", r"^4 trials", r"wrote tune/best_gains\.toml",
               r"^ +tuned +\d"],
    "own_study": [r"^\| ε\(0\) \(rad\) \| seed \|", r"^4 runs now, 0 on the second call \(4 of 4",
                  r"published: MANIFEST\.json, study\.json, study\.md",
                  r"largest start-up torque: [\d.]+ N m"],
    "real_drive": [r"^\| controller \| feasible \| front \| least RMS", r"^\| STA \| \d+ of \d+ \|",
                   r"^\| ComputedTorquePD \| \d+ of \d+ \|.*\| kalman \|"],
}  # fmt: skip


def _scripts() -> list[str]:
    helpers = ("run_all", "_options")  # the runner and the shared options, no tutorials
    return sorted(p.stem for p in TUTORIALS.glob("*.py") if p.stem not in helpers)


def test_every_tutorial_is_checked_and_run_by_run_all():
    sys.path.insert(0, str(TUTORIALS))
    try:
        import run_all
    finally:
        sys.path.remove(str(TUTORIALS))
    assert sorted(run_all.TUTORIALS) == _scripts() == sorted(EXPECTED)


# real_drive's quick search (two controllers, two seeds) is 35-45 s: in .ci/run's slow step
@pytest.mark.parametrize("name", slow_unless(_scripts(), keep=set(_scripts()) - {"real_drive"}))
def test_tutorial_runs_quick(name, tmp_path):
    env = {**os.environ, "FOSMC_TUTORIAL_QUICK": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(TUTORIALS / f"{name}.py"), "--quick", "--out", str(tmp_path)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    for pattern in EXPECTED[name]:
        assert re.search(pattern, proc.stdout, re.M), (pattern, proc.stdout[-3000:])


@pytest.mark.parametrize("name", _scripts())
def test_tutorial_page_shows_the_script_and_a_full_run(name):
    pages = [p for p in PAGES.glob("*.md") if f"examples/tutorials/{name}.py" in p.read_text()]
    assert len(pages) == 1, f"one page of docs/tutorials must include {name}.py, got {pages}"
    text = pages[0].read_text()
    assert f'--8<-- "examples/tutorials/{name}.py"' in text
    assert f'--8<-- "docs/tutorials/output/{name}.txt"' in text
    output = (OUTPUT / f"{name}.txt").read_text()
    assert output.strip(), f"{name}.txt is empty: run examples/tutorials/run_all.py"
    assert re.search(EXPECTED[name][0], output, re.M), EXPECTED[name][0]
    assert "quick" not in output.lower(), f"{name}.txt: run run_all.py without --quick"
