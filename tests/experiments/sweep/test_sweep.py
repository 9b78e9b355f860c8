"""Sweeps: configuration errors, determinism, Dask equals the local pool, resume, failures."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fosmc.experiments.runs import Executor
from fosmc.experiments.sweep.checks import ConfigError
from fosmc.experiments.sweep.config import Sweep
from fosmc.experiments.sweep.study import run_sweep
from fosmc.experiments.sweep.tables import read_rows, summarize
from fosmc.experiments.sweep.toml_file import load_sweep

SMALL = """
[sweep]
runs = 3
seed = 7

[controller]
name = "AFoFxNTSM"

[robot]
perturbation = 0.2

[scenario]
case = 2
horizon = 0.3
disturbance_scale = [0.5, 1.5]
initial_error = 0.05

[axes]
alpha = [0.7, 0.9]
delta4 = { low = 20.0, high = 80.0, log = true }
"""


def _write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "message"} for r in rows]


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        ('[controller]\nname = "PID"\n', "controller.name", "unknown controller 'PID'"),
        ('[controller]\nname = "SMC"\n[scenario]\nhorizn = 1.0\n', "scenario.horizn",
         "unknown key"),
        ('[controller]\nname = "SMC"\n[sweep]\nruns = "ten"\n', "sweep.runs",
         "must be an integer >= 1"),
        ('[controller]\nname = "AFoFxNTSM"\n[axes]\nalpha = [0.5, 1.5]\n', "axes.alpha",
         "alpha must lie in (0, 1)"),
        ('[controller]\nname = "AFoFxNTSM"\n[axes]\nfoo = [1.0]\n', "axes.foo", "has no gain"),
        ('[controller]\nname = "SMC"\n[robot]\nperturbation = 1.5\n', "robot.perturbation",
         "must lie in [0.0, 1.0)"),
        ('[controller]\nname = "SMC"\n[scenario]\ndt = 0.01\n', "scenario.dt",
         "must not exceed control_dt"),
        ('[controller]\nname = "SMC"\n[axes]\nk = { low = 5.0, high = 1.0 }\n', "axes.k",
         "need low < high"),
        ('[controller]\nname = "SMC"\n[sweep]\nengine = "gpu"\n', "sweep.engine",
         "must be one of simulate, runs, auto, lanes"),
        ("[controller]\n", "controller.name", "missing"),
        ("not = [valid\n", "<file>", "not valid TOML"),
    ],
)  # fmt: skip
def test_config_errors_name_file_key_reason(tmp_path, text, key, reason):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: ") and reason in msg, msg


def test_plan_is_deterministic_and_sized(tmp_path):
    sw = load_sweep(_write(tmp_path, SMALL))
    assert sw.n_runs == 6
    a, b = sw.plan(), sw.plan()
    assert a == b and [s.index for s in a] == list(range(6))
    assert {s.gains["alpha"] for s in a} == {0.7, 0.9}
    assert all(20.0 <= s.gains["delta4"] <= 80.0 for s in a)


def test_serial_equals_pool(tmp_path):
    sw = load_sweep(_write(tmp_path, SMALL))
    run_sweep(sw, tmp_path / "serial", executor=Executor(scheduler="serial"))
    run_sweep(sw, tmp_path / "pool", executor=Executor(workers=2, batch_size=1))
    assert _strip(read_rows(tmp_path / "serial")) == _strip(read_rows(tmp_path / "pool"))
    assert all(r["status"] == "ok" for r in read_rows(tmp_path / "pool"))


@pytest.mark.slow  # compiles the lane engine for AFoFxNTSM (~50 s); CI's slow step runs it
def test_a_sweep_on_the_lane_engine_gives_the_same_rows_to_rounding(tmp_path):
    sw = load_sweep(_write(tmp_path, SMALL))
    lanes = Sweep(**{**sw.__dict__, "engine": "auto"})
    run_sweep(sw, tmp_path / "simulate", executor=Executor(scheduler="serial", batch_size=6))
    run_sweep(lanes, tmp_path / "lanes", executor=Executor(workers=2, batch_size=3))
    a, b = read_rows(tmp_path / "simulate"), read_rows(tmp_path / "lanes")
    assert [r["status"] for r in a] == [r["status"] for r in b] == ["ok"] * 6
    for ra, rb in zip(a, b, strict=True):
        for k, v in ra.items():  # the lane engine's bound (tests/sim/test_lane_engine.py)
            if isinstance(v, float) and k != "seed":
                assert rb[k] == pytest.approx(v, rel=1e-8, abs=1e-12), k
            else:
                assert rb[k] == v, k
    with pytest.raises(Exception, match="engine"):  # another loop: another fingerprint
        run_sweep(lanes, tmp_path / "simulate", executor=Executor(scheduler="serial"))


def test_dask_local_cluster_equals_local_pool(tmp_path):
    pytest.importorskip("distributed")
    sw = load_sweep(_write(tmp_path, SMALL))
    run_sweep(sw, tmp_path / "pool", executor=Executor(workers=2))
    table = run_sweep(sw, tmp_path / "dask", executor=Executor(scheduler="local", workers=2))
    assert table.exists()
    assert _strip(read_rows(tmp_path / "pool")) == _strip(read_rows(tmp_path / "dask"))


def test_a_diverging_run_is_recorded_and_the_others_complete(tmp_path):
    sw = Sweep(controller="FoFxNTSM", grid={"delta4": [1e-3, 50.0], "delta5": [1e-3, 50.0]},
               case=2, horizon=2.0, disturbance_scale=(10.0, 10.0), q_bound=2.0)  # fmt: skip
    run_sweep(sw, tmp_path, executor=Executor(scheduler="serial"))
    rows = read_rows(tmp_path)
    status = {(r["gain.delta4"], r["gain.delta5"]): r["status"] for r in rows}
    assert status[(1e-3, 1e-3)] == "diverged" and status[(50.0, 50.0)] == "ok"
    assert "diverged at t =" in next(r for r in rows if r["status"] == "diverged")["message"]
    assert sum(r["status"] == "ok" for r in rows) == 3
    assert summarize(rows).startswith("4 runs: 3 ok, 1 failed")


def test_resume_after_sigkill(tmp_path):
    # 24 runs of 4 s, about 0.1 s each once compiled: long enough to be killed part-way
    cfg = _write(tmp_path, SMALL.replace("runs = 3", "runs = 12").replace("0.3", "4.0"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "fosmc.cli", "sweep", str(cfg), "--out", str(out), "--quiet",
           "--workers", "1"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "runs").glob("run-*.json"))) < 3:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    n_before = len(list((out / "runs").glob("run-*.json")))
    assert 3 <= n_before < 24, n_before
    assert not list((out / "runs").glob("*.tmp"))  # no half-written file looks complete
    subprocess.run(cmd, check=True, capture_output=True)
    rows = read_rows(out)
    assert [r["index"] for r in rows] == list(range(24))
    import pyarrow.parquet as pq

    table = pq.read_table(out / "results.parquet").to_pydict()
    assert sorted(table["index"]) == list(range(24))
    assert all(json.loads((out / "runs" / f"run-{i:06d}.json").read_text())["row"]["index"] == i
               for i in range(24))  # fmt: skip


def test_save_traces_and_friction(tmp_path):
    sw = Sweep(controller="SMC", runs=2, horizon=0.2, perturbation=0.1,
               viscous=(1.0, 1.0, 1.0), coulomb=(0.5, 0.5, 0.5))  # fmt: skip
    run_sweep(sw, tmp_path, save_traces=True, executor=Executor(scheduler="serial"))
    traces = sorted((tmp_path / "traces").glob("run-*.npz"))
    assert [t.name for t in traces] == ["run-000000.npz", "run-000001.npz"]
    from fosmc import load

    assert load(traces[0]).q.shape == (2001, 3)
    rows = read_rows(tmp_path)
    assert rows[0]["rms.q1"] != rows[1]["rms.q1"]  # different draws of the perturbation


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        ('[controller]\nname = "SMC"\n[scenario]\nname = "circle"\n', "scenario.name",
         "must be one of paper, joint_sinusoid"),
        ('[controller]\nname = "SMC"\n[scenario]\nname = "joint_sinusoid"\ncase = 1\n',
         "scenario.case", "tracks a joint sinusoid"),
    ],
)  # fmt: skip
def test_the_scenario_is_named_and_checked(tmp_path, text, key, reason):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: ") and reason in msg, msg


def test_the_scenario_defaults_by_the_robot_and_the_spec_has_one_layout():
    sw = Sweep(controller="SMC", runs=2, horizon=0.1, perturbation=0.1)
    assert sw.scenario == "paper"
    sine = Sweep(controller="SMC", runs=2, horizon=0.1, scenario="joint_sinusoid",
                 initial_error=0.01)  # fmt: skip
    assert sine.scenario == "joint_sinusoid" and sine.case == 2
    assert {f for f in vars(sw.plan()[0])} == {"index", "seed", "gains", "draws"}
    assert sw.plan() != Sweep(controller="SMC", runs=2, horizon=0.1, seed=1).plan()


def test_a_six_joint_robot_with_friction_runs(tmp_path):
    pytest.importorskip("pinocchio")
    from fosmc.robots import example_urdf

    try:
        example_urdf("ur5")
    except FileNotFoundError:
        pytest.skip("example-robot-data is not installed")
    sw = Sweep(controller="ComputedTorquePD", robot="ur5", runs=2, horizon=0.05,
               perturbation=0.2, viscous=(1.0,) * 6, initial_error=0.01)  # fmt: skip
    assert sw.scenario == "joint_sinusoid"
    run_sweep(sw, tmp_path, executor=Executor(scheduler="serial"))
    rows = read_rows(tmp_path)
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
