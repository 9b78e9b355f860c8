"""The realism traces: checked when read (a bad one is named and its run made again), and a
resumed study that equals an uninterrupted one, file for file."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fosmc.experiments.realism import runner
from fosmc.experiments.realism.study import RealismSettings, run_study
from fosmc.experiments.realism.traces import (
    ARRAYS,
    TraceError,
    load_trace,
    save_trace,
    trace_path,
)

ENTRIES = ("case2/AFoFxNTSM/paper", "case2/ATDENTSM/paper")
# ideal and encoder: every run traced, and the encoder figure reads the traces
TRACED = RealismSettings.quick(conditions=("ideal", "encoder"), entries=ENTRIES[:1], horizon=1.5)


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (its relative path -> its bytes), fosmc's lock aside."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.startswith(".fosmc")}  # fmt: skip


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """The traced study (copied by the tests, never changed)."""
    out = tmp_path_factory.mktemp("traces") / "a"
    run_study(out, TRACED, scheduler="serial")
    return out


def _truncate(t: Path) -> None:
    p = t / "run-000000.npz"
    p.write_bytes(p.read_bytes()[:200])


def _swap(t: Path) -> None:
    a, b = (t / "run-000000.npz").read_bytes(), (t / "run-000001.npz").read_bytes()
    (t / "run-000000.npz").write_bytes(b)
    (t / "run-000001.npz").write_bytes(a)


def _foreign(t: Path) -> None:
    """Run 0's trace as another study (another fingerprint) writes it."""
    spec = next(s for s in runner.plan(TRACED.selected_conditions(), TRACED.selected_entries(),
                                       TRACED.seeds, TRACED.seed) if s.index == 0)  # fmt: skip
    with np.load(t / "run-000000.npz") as d:
        arrays = {k: d[k] for k in ARRAYS}
    save_trace(t / "run-000000.npz", spec, "f" * 64, arrays)


def test_a_trace_is_read_only_as_the_trace_of_its_run(tmp_path):
    specs = runner.plan(TRACED.selected_conditions(), TRACED.selected_entries(), 1, 0)
    arrays = {"time": np.linspace(0, 1, 5), "error": np.ones((5, 3)), "tau": np.ones((5, 3)),
              "tau_max": np.full(3, np.inf)}  # fmt: skip
    a, b = (trace_path(tmp_path, s) for s in specs)
    save_trace(a, specs[0], "study", arrays)
    assert load_trace(a, specs[0], "study")["tau"].shape == (5, 3)
    assert load_trace(tmp_path / "none.npz", specs[0], "study") is None  # no trace: no run
    for path, spec, study, why in [
        (a, specs[1], "study", "records run 0 .*, not run 1"),  # swapped
        (a, specs[0], "another", "records run 0 .* of another study"),  # foreign
    ]:
        with pytest.raises(TraceError, match=f"trace {re.escape(str(path))}: {why}"):
            load_trace(path, spec, study)
    b.write_bytes(a.read_bytes()[:100])  # truncated
    with pytest.raises(TraceError, match=f"trace {re.escape(str(b))}: truncated or unreadable"):
        load_trace(b, specs[1], "study")
    np.savez(b, time=arrays["time"])  # another .npz
    with pytest.raises(TraceError, match=r"not a trace of fosmc realism \(no error, tau"):
        load_trace(b, specs[1], "study")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("damage", "why"),
    [(_truncate, "truncated or unreadable"), (_swap, "records run 1 .*not run 0"),
     (_foreign, "of another study")],
)  # fmt: skip
def test_a_bad_trace_is_named_and_its_run_made_again(study, tmp_path, damage, why):
    out = tmp_path / "study"
    shutil.copytree(study, out)
    before = tree(out)
    damage(out / "traces")
    notes: list[str] = []
    r = run_study(out, TRACED, scheduler="serial", log=notes.append)
    said = " | ".join(notes)
    assert re.search(f"trace {re.escape(str(out / 'traces' / 'run-000000.npz'))}: .*{why}", said)
    assert "run 0 is run again" in said
    assert r["counts"]["executed"] >= 1  # the damaged run (and a swapped partner) made again
    after = tree(out)
    for name in before:  # the traces and run files as they were before the damage
        if name.startswith(("traces/", "runs/")):
            assert after[name] == before[name], name


def _comparable(name: str, data: bytes) -> bytes:
    """A file's bytes without what states the session, not the study (see the test)."""
    if name == "MANIFEST.json":
        m = json.loads(data)
        m.pop("date")
        return json.dumps(m, sort_keys=True).encode()
    if name.startswith("realism."):
        text = data.decode()
        text = re.sub(r"\d+ simulated now, \d+ found done", "N simulated now, M found done", text)
        if name == "realism.json":
            d = json.loads(text)
            d["counts"].pop("executed"), d["counts"].pop("done_before")
            text = json.dumps(d, sort_keys=True)
        return text.encode()
    return data


KILLED_IN_REPORT = """
import os, signal, sys
from fosmc.experiments.realism import report
from fosmc.experiments.realism import runner
from fosmc.experiments.realism.study import RealismSettings, run_study
from fosmc.experiments.realism.traces import (
    ARRAYS,
    TraceError,
    load_trace,
    save_trace,
    trace_path,
)

real = report.write_report

def killed(*args, **kwargs):
    real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGKILL)  # the report written in the staging folder, not swapped in

report.write_report = killed
st = RealismSettings.quick(conditions=("ideal", "encoder", "model_20"),
                           entries=("case2/AFoFxNTSM/paper", "case2/ATDENTSM/paper"), horizon=1.5)
run_study(sys.argv[1], st, scheduler="serial")
"""


@pytest.mark.slow
def test_a_resumed_study_equals_an_uninterrupted_one_file_for_file(tmp_path):
    """Interrupted (Ctrl-C), resumed and killed in its report, resumed again: every file is
    the same as an uninterrupted study's, but the date and the session's counts, and no
    staging folder is left beside it.

    ``MANIFEST.json``'s date is when it was written; ``realism.json``, ``.md`` and
    ``.html`` say how many runs this session simulated and how many it found done
    (8 of 8 after the kill, 0 of 8 uninterrupted).
    """
    st = RealismSettings.quick(conditions=("ideal", "encoder", "model_20"), entries=ENTRIES,
                               horizon=1.5)  # fmt: skip
    whole, resumed = tmp_path / "whole", tmp_path / "resumed"
    run_study(whole, st, scheduler="serial")

    def interrupt(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(resumed, st, scheduler="serial", progress=interrupt)
    assert len(list((resumed / "runs").glob("run-*.json"))) == 4
    # resumed, every run made, then killed (SIGKILL) while it writes the report
    proc = subprocess.run([sys.executable, "-c", KILLED_IN_REPORT, str(resumed)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == -9, proc.stderr
    assert any(p.name.startswith(".resumed.staging-") for p in tmp_path.iterdir())
    r = run_study(resumed, st, scheduler="serial")
    assert r["counts"]["done_before"] == 8 and r["counts"]["executed"] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["resumed", "whole"]  # nothing left
    a, b = tree(whole), tree(resumed)
    assert sorted(a) == sorted(b)
    assert sum(n.startswith("traces/") for n in a) >= 3  # the traced runs that did not diverge
    differ = [n for n in a if a[n] != b[n]]
    assert set(differ) <= {"MANIFEST.json", "realism.json", "realism.md", "realism.html"}
    for name in a:
        assert _comparable(name, a[name]) == _comparable(name, b[name]), name
