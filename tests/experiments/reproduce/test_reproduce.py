"""`fosmc reproduce`: the quick run in CI, the files, the numbers, the report, the errors."""

import csv
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

import fosmc
from fosmc import control, metrics, robots, scenarios
from fosmc.cli import main
from fosmc.experiments.paper import claims, readings
from fosmc.experiments.reproduce.figures import FIGURES
from fosmc.experiments.reproduce.settings import ReproduceSettings
from fosmc.experiments.reproduce.study import reproduce
from fosmc.sim.platform import compile_platform

QUICK = ReproduceSettings.quick()
EXPECTED = [f"fig{n:02d}.png" for n in FIGURES] + [
    "MANIFEST.json", "fixed_time.png", "fixed_time_table.md", "metrics_table.md", "pareto.csv",
    "pareto_case1.png", "pareto_case2.png", "readings.csv", "report.html", "report.json",
    "report.md", "rms_table.csv", "rms_table.md", "verdicts.json",
]  # fmt: skip


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return out, reproduce(out, QUICK)


def test_every_expected_file_exists_and_is_not_empty(quick_run):
    out, result = quick_run
    for name in EXPECTED:
        assert (out / name).stat().st_size > 0, name
    assert sorted(EXPECTED) == result["files"]


def _md_rows(md: str, header_start: str) -> list[list[str]]:
    """The rows of the Markdown table whose header starts with ``header_start``."""
    lines = md.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("| " + header_start))
    rows = []
    for ln in lines[i:]:
        if not ln.startswith("|"):
            break
        if ln.startswith("|---"):
            continue
        cells = re.split(r"(?<!\\)\|", ln.strip())[1:-1]  # split on unescaped |
        rows.append([c.strip() for c in cells])
    return rows


def test_verdict_table_keeps_every_cell_in_its_column(quick_run):
    out, result = quick_run
    md = (out / "report.md").read_text()
    rows = _md_rows(md, "claim | rule")
    assert len(rows) == 1 + len(result["verdicts"])
    assert all(len(r) == 5 for r in rows), [len(r) for r in rows]
    assert any("‖s‖" in r[1] or "‖s‖" in r[0] for r in rows)  # a rule with bars survived
    for r, v in zip(rows[1:], result["verdicts"], strict=True):
        assert r[3] == v.verdict
    html = (out / "report.html").read_text()
    assert html.count("<tr>") >= len(result["verdicts"]) + 1


def test_verdicts_json_is_complete(quick_run):
    out, result = quick_run
    data = json.loads((out / "verdicts.json").read_text())
    assert data["quick"] is True
    keys = [v["key"] for v in data["verdicts"]]
    assert len(keys) == len(set(keys)) == len(result["verdicts"])
    assert {s.key for s in claims.COMPARATIVE} <= set(keys)
    for v in data["verdicts"]:
        assert {"claim", "rule", "measured", "values", "verdict", "robust", "robustness"} <= set(v)
        assert v["verdict"].endswith("(quick run)")
    # each comparative claim: the paper's window and its verdict there and in the steady one,
    # the search-noise margin, and each controller's share of front points on a bound
    for v in (v for v in data["verdicts"] if v["key"] in {s.key for s in claims.COMPARATIVE}):
        x = v["values"]
        assert x["window"] == "whole" and x["windows"]["whole"]["target"].endswith(
            ("_whole", "settling")
        )
        # a margin >= 1, or null: unbounded (JSON's inf), where one search lacked the point
        assert x["noise_margin"] is None or x["noise_margin"] >= 1.0
        assert set(x["bound_shares"]) == {"a", "b"}
        for side in ("a", "b"):
            assert all({"lo", "hi", "physical", "flat", "binds"} <= set(s)
                       for s in x["bound_shares"][side].values())  # fmt: skip
        if x["target"] != "settling":
            assert x["windows"]["steady"]["target"].endswith("_steady")
            assert x["verdict_steady"] == x["windows"]["steady"]["verdict"]
        assert v["robustness"], v["key"]
        for r in v["robustness"]:
            every = r["setting"].startswith("every budget of the fronts")
            assert set(r) == {"setting", "verdict", "measured"} | ({"counts"} if every else set())
            if every:  # the counts as data, beside the sentence that states them
                c = r["counts"]
                assert c["a"] + c["b"] + c["tie"] <= c["budgets"]
                assert f"better at {c['a']}," in r["measured"]
        assert v["robust"] == all(r["verdict"] == v["verdict"] for r in v["robustness"])
    assert set(data["fair_search"]) == {"1", "2"}


def test_report_says_quick(quick_run):
    out, _ = quick_run
    assert "QUICK RUN" in (out / "report.md").read_text().splitlines()[0]
    assert "QUICK RUN" in (out / "report.html").read_text()


def test_report_numbers_are_the_simulators(quick_run):
    out, _ = quick_run
    sc = scenarios.paper_case(2, QUICK.horizon)
    direct = fosmc.simulate(robots.Puma560(), control.AFoFxNTSM.paper(), sc, dt=QUICK.dt,
                            control_dt=QUICK.control_dt)  # fmt: skip
    with open(out / "rms_table.csv") as fh:
        row = next(r for r in csv.DictReader(fh) if r["run"] == "case2/AFoFxNTSM")
    np.testing.assert_array_equal([float(row[f"ours_q{j}"]) for j in (1, 2, 3)],
                                  metrics.rms(direct))  # fmt: skip
    assert [float(row[f"paper_q{j}"]) for j in (1, 2, 3)] == [0.0124, 0.0125, 0.0123]
    assert f"{metrics.rms(direct)[0]:.4g}" in (out / "report.md").read_text()


def test_pareto_and_readings_tables(quick_run):
    out, result = quick_run
    with open(out / "pareto.csv") as fh:
        rows = list(csv.DictReader(fh))
    seen = {(r["case"], r["controller"]) for r in rows if r["source"] == "front"}
    assert seen == {("1", "FoFxNTSM"), ("1", "ATDENTSM"), ("2", "AFoFxNTSM"),
                    ("2", "FoFxNTSM"), ("2", "ATDENTSM")}  # fmt: skip
    for r in rows:
        for k in ("rms_steady", "peak_tau_steady", "chattering_steady", "rms_startup"):
            assert math.isfinite(float(r[k])), (k, r)
        json.loads(r["gains"])
    with open(out / "readings.csv") as fh:
        rd = list(csv.DictReader(fh))
    n = (
        2 * len(readings.INITIAL) * 2 * 1 * 2
    )  # controllers, initials, horizons, control_dt, windows
    assert len(rd) == n == len(result["readings"])
    assert {r["initial"] for r in rd} == set(readings.INITIAL)


@pytest.mark.slow  # a second quick reproduction (the fixture's is the first): in .ci/run
def test_cli_quick(tmp_path, capsys):
    assert main(["reproduce", "--quick", "--quiet", "--out", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    assert "report.md" in out and "robustness:" in out and "(quick run)" in out


def test_not_writable_is_a_one_line_error(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["reproduce", "--quick", "--quiet", "--out", str(target / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fosmc: error: output folder") and "not writable" in err
    assert "\n" not in err


@pytest.mark.parametrize("argv", [["--bogus"], ["--format", "gif"]])
def test_bad_options_exit_non_zero_without_traceback(argv):
    r = subprocess.run([sys.executable, "-m", "fosmc.cli", "reproduce", *argv],
                       capture_output=True, text=True, check=False)  # fmt: skip
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_missing_fair_data_is_a_clear_error(tmp_path, capsys):
    assert main(["reproduce", "--quick", "--quiet", "--out", str(tmp_path / "r"),
                 "--fair-data", str(tmp_path / "nowhere")]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "cannot read fair-search data" in err and "Traceback" not in err


def test_a_failed_run_leaves_the_previous_folder_as_it_was(quick_run, tmp_path, monkeypatch):
    import importlib
    import shutil

    rp = importlib.import_module(
        "fosmc.experiments.reproduce.study"
    )  # the module, not the function

    out = tmp_path / "out"
    shutil.copytree(quick_run[0], out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def boom(*args, **kwargs):
        raise RuntimeError("killed half-way")

    monkeypatch.setattr(rp, "paper_figures", boom)  # after every simulation, before the report
    with pytest.raises(RuntimeError, match="half-way"):
        reproduce(out, QUICK)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging folder left behind
    manifest = json.loads((out / "MANIFEST.json").read_text())
    assert manifest["quick"] is True and sorted(manifest["files"]) == sorted(
        n for n in EXPECTED if n != "MANIFEST.json"
    )
    assert manifest["platform"] == compile_platform()  # what computed it, for a comparison


def test_a_folder_of_other_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(OSError, match=r"no MANIFEST\.json"):
        reproduce(tmp_path, QUICK)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    link = tmp_path.parent / f"{tmp_path.name}-link"
    link.symlink_to(tmp_path)
    with pytest.raises(OSError, match="symbolic link"):
        reproduce(link, QUICK)


@pytest.mark.slow
def test_full_run(tmp_path):
    result = reproduce(tmp_path, ReproduceSettings())
    assert len(result["verdicts"]) == len(claims.COMPARATIVE) + 4
    assert all(not v.verdict.endswith("(quick run)") for v in result["verdicts"])


def test_ctrl_c_stops_within_two_seconds_and_leaves_the_folder(tmp_path):
    import os
    import signal
    import time

    out = tmp_path / "r"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fosmc.cli", "reproduce", "--quiet", "--out", str(out)],
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    time.sleep(8.0)  # into the simulations of the full run (it takes 35-45 s)
    assert proc.poll() is None, "finished before the interrupt"
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=10)
    finally:  # a hang fails this test alone: the process is reaped and its pipe closed here
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    elapsed = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert elapsed < 2.0, elapsed
    assert err.strip().splitlines() == [
        "interrupted; the output folder was left as it was (nothing half-written)"
    ]
    assert [p.name for p in tmp_path.iterdir()] == ["r"] and not any(out.iterdir())


def test_the_tasks_go_to_one_executor_of_the_settings():
    from fosmc.experiments.runs import Executor

    assert ReproduceSettings(workers=0).executor() == Executor("serial", batch_size=1)
    assert ReproduceSettings(workers=3).executor() == Executor(None, 4, batch_size=1)
    assert ReproduceSettings(workers=1, scheduler="local").executor().scheduler == "local"
    remote = ReproduceSettings(workers=1, scheduler="tcp://127.0.0.1:8786").executor()
    assert remote.workers is None  # a remote cluster's workers are its own
    with pytest.raises(TypeError, match="scheduler must be None or a string"):
        ReproduceSettings(scheduler=3)


TINY = ReproduceSettings(horizon=1.0, dt=5e-4, control_dt=1e-3, t_w=0.3,
                         sweep_magnitudes=(1e-2, 1.0), sweep_horizon=0.2, sweep_dt=1e-4,
                         is_quick=True, workers=0)  # fmt: skip


def _numbers(runs) -> tuple:
    """What a reproduction's report is made of (not the kept traces, checked apart)."""
    return (runs.base_sums, runs.rerun, runs.sweeps, runs.rd, runs.ideal, runs.alias)


# A Dask worker is another process that loads, or compiles, the loops apart from this one;
# numbers from separately compiled code are compared to a rounding bound, not bit for bit
# (once in CI, one steady RMS of one run of 24 under one toggle differed by 8 ulp from
# this process's, every other number being equal). 1e-12 is 4500 ulp: far below anything
# a report shows (4 significant digits), far above the rounding seen.
REL = 1e-12


def _differences(a, b, where: str = "") -> list[str]:
    """Where two nested results differ: floats beyond ``REL``, anything else at all."""
    import dataclasses

    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{where}: {type(a).__name__} != {type(b).__name__}"]
        return [d for f in dataclasses.fields(a)
                for d in _differences(getattr(a, f.name), getattr(b, f.name),
                                      f"{where}.{f.name}")]  # fmt: skip
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [f"{where}: keys {sorted(map(str, set(a) ^ set(b)))}"]
        return [d for k in a for d in _differences(a[k], b[k], f"{where}[{k!r}]")]
    if isinstance(a, (list, tuple, np.ndarray)) and isinstance(b, (list, tuple, np.ndarray)):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in _differences(x, y, f"{where}[{i}]")]  # fmt: skip
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        same = (math.isnan(a) and math.isnan(b)) or a == b or math.isclose(a, b, rel_tol=REL)
        return [] if same else [f"{where}: {a!r} != {b!r}"]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def test_the_comparison_of_results_sees_a_difference():
    a = {"x": [1.0, 2.0, {"y": float("inf")}], "s": "ok"}
    assert _differences(a, {"x": [1.0, 2.0 * (1 + 1e-14), {"y": float("inf")}], "s": "ok"}) == []
    assert _differences(a, {"x": [1.0, 2.0 * (1 + 1e-9), {"y": float("inf")}], "s": "ok"})
    assert _differences(a, {"x": [1.0, 2.0, {"y": 1.0}], "s": "ok"})
    assert _differences(a, {"x": [1.0, 2.0, {"y": float("inf")}], "s": "no"})
    assert _differences(a, {"x": [1.0, 2.0], "s": "ok"})


@pytest.fixture(scope="module")
def tiny_serial():
    from fosmc.experiments.reproduce.runs import run_all

    return run_all(TINY, lambda label: None)


@pytest.mark.slow  # 20-40 s: a Dask LocalCluster starts; in .ci/run's slow step
@pytest.mark.parametrize("scheduler, workers", [(None, 1), ("local", 1)])
def test_the_numbers_do_not_depend_on_the_executor(tiny_serial, scheduler, workers):
    """This process, a pool of two, a Dask LocalCluster of two: the same numbers, to rounding."""
    import dataclasses

    pytest.importorskip("distributed") if scheduler == "local" else None
    from fosmc.experiments.reproduce.runs import run_all

    st = dataclasses.replace(TINY, workers=workers, scheduler=scheduler)
    got = run_all(st, lambda label: None)
    assert len(tiny_serial.rerun) > 3 and len(tiny_serial.sweeps) == 4  # the base and 3 settings
    assert _differences(_numbers(got), _numbers(tiny_serial)) == []
    assert sorted(got.kept) == sorted(tiny_serial.kept) and got.kept
    for name, res in tiny_serial.kept.items():
        np.testing.assert_allclose(got.kept[name].q, res.q, rtol=REL, atol=0)
        np.testing.assert_allclose(got.kept[name].tau, res.tau, rtol=REL, atol=0)
