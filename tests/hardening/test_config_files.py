"""Gains, sweep and tune files: every wrong key, type or size is refused, naming file and key."""

import math
import time

import pytest

from fosmc.cli import main
from fosmc.experiments.sweep.checks import ConfigError
from fosmc.experiments.sweep.config import Sweep
from fosmc.experiments.sweep.toml_file import load_sweep
from fosmc.experiments.tune.config import gains_from_toml
from fosmc.experiments.tune.search import tune

from ._util import SMALL_TUNE, needs_ur5, write

GAINS = '[controller]\nname = "AFoFxNTSM"\n\n[controller.gains]\n'


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        # a typo of the section: today the paper's gains run, exit 0
        ('[controller]\nname = "AFoFxNTSM"\n\n[controller.gain]\ndelta4 = 40.0\n',
         "controller.gain", "unknown key; valid keys are gains, name"),
        ('[controler]\nname = "AFoFxNTSM"\n', "controler", "unknown section"),
        (GAINS + "delta4 = true\n", "controller.gains.delta4",
         "expected a number, got true (a boolean)"),
        (GAINS + 'delta4 = "50"\n', "controller.gains.delta4",
         "expected a number, got '50' (a string)"),
        (GAINS + "delta4 = 40.0\nfoo = 1.0\n", "controller.gains.foo",
         "AFoFxNTSM has no gain 'foo'"),
        (GAINS + "delta4 = -1.0\n", "controller.gains.delta4", "delta4 must lie in"),
        (GAINS + "l_hat0 = 1.0\n", "controller.gains.l_hat0",
         "expected an array of numbers, got 1.0"),
        (GAINS + "fractional_method = 3\n", "controller.gains.fractional_method",
         "expected a string"),
        ('[controller]\nname = "AFoFxNTSM"\nkind = "rl"\n', "controller.kind", "unknown key"),
        ('[controller]\nname = "PID"\n', "controller.name", "unknown controller 'PID'"),
    ],
)  # fmt: skip
def test_a_bad_gains_file_names_file_key_and_type(tmp_path, capsys, text, key, reason):
    path = write(tmp_path, text, "gains.toml")
    with pytest.raises(ConfigError) as info:
        gains_from_toml(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: ") and reason in msg, msg
    assert main(["simulate", "--gains", str(path), "--horizon", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fosmc: error: {path}: {key}: ") and err.count("\n") == 1, err


def test_a_good_gains_file_gives_floats(tmp_path):
    path = write(tmp_path, GAINS + "delta4 = 40\nl_hat0 = [0, 0.1, 0]\n", "gains.toml")
    assert gains_from_toml(path) == ("AFoFxNTSM", {"delta4": 40.0, "l_hat0": (0.0, 0.1, 0.0)})


SWEEP = '[controller]\nname = "SMC"\n'


@pytest.mark.parametrize(
    ("text", "key", "reason"),
    [
        # log = "no" was taken as true
        (SWEEP + '[axes]\nk = { low = 1.0, high = 30.0, log = "no" }\n', "axes.k.log",
         "expected true or false, got 'no' (a string)"),
        (SWEEP + "[axes]\nk = { low = true, high = 30.0 }\n", "axes.k.low",
         "expected a finite number, got true"),
        (SWEEP + "[axes]\nk = [10.0, true]\n", "axes.k", "expected a number, got true"),
        (SWEEP + '[controller.gains]\nk = "20"\n', "controller.gains.k", "expected a number"),
        (SWEEP + "[scenario]\ncase = true\n", "scenario.case", "must be 1 or 2, got true"),
        (SWEEP + "[scenario]\ncase = 2.0\n", "scenario.case", "must be 1 or 2"),
        (SWEEP + "[robot]\nviscous = [1.0, true, 1.0]\n", "robot.viscous",
         "must be an array of numbers >= 0"),
        (SWEEP + "[robot]\nname = 5\n", "robot.name", "expected a string"),
        (SWEEP + "[scenario]\nhorizon = 1.00005\n", "scenario.horizon",
         "must be an integer multiple of dt"),
        (SWEEP + "[scenario]\nhorizon = 5e-5\n", "scenario.dt", "must not exceed the horizon"),
        (SWEEP + "[tune]\ntrials = 3\n", "tune", "applies to fosmc tune only"),
        (SWEEP + "[sweep]\nmetrics = []\n", "sweep.metrics", "non-empty"),
    ],
)  # fmt: skip
def test_a_bad_sweep_file_names_file_key_and_reason(tmp_path, text, key, reason):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_sweep(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: ") and reason in msg, msg


def test_absurd_sizes_are_refused_before_anything_is_allocated(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=r"sweep\.runs: 1000000000 runs x 1 grid points .* "
                                          r"need about \d+ bytes \(.*TiB\)"):  # fmt: skip
        load_sweep(write(tmp_path, SWEEP + "[sweep]\nruns = 1000000000\n"))
    big = r"scenario\.horizon: 1e\+09 s at dt = 0\.0001 s is 10000000000000 steps, whose arrays"
    with pytest.raises(ConfigError, match=big + r" need \d+ bytes"):
        load_sweep(write(tmp_path, SWEEP + "[scenario]\nhorizon = 1e9\n"))
    k = ", ".join(f"{10.0 + i}" for i in range(100))
    lam = ", ".join(f"{1.0 + i}" for i in range(100))
    grid = f"[axes]\nk = [{k}]\nlam = [{lam}]\n"
    with pytest.raises(ConfigError, match="split the sweep"):
        load_sweep(write(tmp_path, SWEEP + "[sweep]\nruns = 100000\n" + grid))
    assert time.perf_counter() - t0 < 5


def test_numbers_are_one_sweep_whatever_their_spelling():
    a = Sweep(controller="SMC", gains={"k": 20}, horizon=1, grid={"lam": [5, 10.0]})
    b = Sweep(controller="SMC", gains={"k": 20.0}, horizon=1.0, grid={"lam": [5.0, 10.0]})
    assert a == b and isinstance(a.gains["k"], float)


TUNE = SMALL_TUNE.format(horizon=0.1, trials=2)


@pytest.mark.parametrize(
    ("extra", "key", "reason"),
    [
        ("weights = { rms = nan }\n", "tune.weights.rms", "must be a finite number >= 0, got nan"),
        ("weights = { rms = 0.0 }\n", "tune.weights", "every weight is 0"),
        ("weights = { rms = true }\n", "tune.weights.rms", "got true (a boolean)"),
        ('study = 3\n', "tune.study", "must be a non-empty string"),
        ('seed = 1.5\n', "tune.seed", "must be an integer"),
    ],
)  # fmt: skip
def test_a_bad_tune_section_is_refused(tmp_path, extra, key, reason):
    text = TUNE.replace("seed = 1\n", "") + extra
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        tune(path, tmp_path / "out")
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: ") and reason in msg, msg
    assert not (tmp_path / "out" / "best_gains.toml").exists()


@pytest.mark.parametrize(
    ("section", "line", "key"),
    [
        ("sweep", "runs = 4", "sweep"),
        ("robot", "perturbation = 0.2", "robot.perturbation"),
        ("scenario", "initial_error = 0.1", "scenario.initial_error"),
        ("scenario", "disturbance_scale = [0.5, 1.5]", "scenario.disturbance_scale"),
    ],
)
def test_a_tune_file_refuses_what_only_a_monte_carlo_uses(tmp_path, section, line, key):
    if section == "scenario":
        text = TUNE.replace("[scenario]\n", f"[scenario]\n{line}\n")
    else:
        text = TUNE + f"\n[{section}]\n{line}\n"
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=f"{key}: does not apply to fosmc tune"):
        tune(path, tmp_path / "out")


def test_zero_trials_is_refused(tmp_path, capsys):
    path = write(tmp_path, TUNE)
    with pytest.raises(ValueError, match="trials must be an integer >= 1, got 0"):
        tune(path, tmp_path / "out", trials=0)
    assert main(["tune", str(path), "--trials", "0", "--out", str(tmp_path / "o")]) == 2
    assert "--trials must be >= 1, got 0" in capsys.readouterr().err


def test_all_trials_diverging_writes_no_best_gains(tmp_path):
    # a q_bound nothing meets: every trial scores the penalty
    text = TUNE.replace("horizon = 0.1\n", "horizon = 0.1\nq_bound = 1e-9\n")
    path = write(tmp_path, text)
    with pytest.raises(RuntimeError, match="none of the 2 trials gave a finite objective"):
        tune(path, tmp_path / "out")
    assert not (tmp_path / "out" / "best_gains.toml").exists()
    assert (tmp_path / "out" / "trials.csv").exists()


def test_tune_on_a_urdf_robot_runs(tmp_path):
    needs_ur5()
    text = ('[controller]\nname = "ComputedTorquePD"\n[robot]\nname = "ur5"\n'
            "[scenario]\nhorizon = 0.05\n[axes]\nkp = { low = 100.0, high = 900.0 }\n"
            "[tune]\ntrials = 1\n")  # fmt: skip
    report = tune(write(tmp_path, text), tmp_path / "out")
    assert "1 trials in" in report
    best = float(report.split("best objective              : ")[1].split()[0])
    assert math.isfinite(best)
