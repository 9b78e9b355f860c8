"""The command line: missing extras named, ranges, options that do not apply, honest headers."""

import importlib
import sys

import pytest

from fosmc.cli import main

from ._util import SMALL_SWEEP, SMALL_TUNE, needs_ur5, write


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("module", "argv", "extra"),
    [
        ("distributed", ["sweep", "{cfg}", "--scheduler", "local", "--out", "{out}"], "dist"),
        ("optuna", ["tune", "{tune}", "--out", "{out}"], "tune"),
        ("pinocchio", ["simulate", "--robot", "puma560", "--horizon", "0.01"], "urdf"),
        ("pinocchio", ["compare", "--robot", "puma560", "--out", "{out}"], "urdf"),
    ],
)
def test_a_missing_extra_is_named(tmp_path, monkeypatch, capsys, module, argv, extra):
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=1, horizon=0.01))
    tcfg = write(tmp_path, SMALL_TUNE.format(horizon=0.01, trials=1), "tune.toml")
    monkeypatch.setitem(sys.modules, module, None)  # the import fails as if not installed
    args = [a.format(cfg=cfg, tune=tcfg, out=tmp_path / "out") for a in argv]
    assert main(args) == 2
    err = _err(capsys)
    assert f"pip install 'fosmc[{extra}]'" in err and module in err and err.count("\n") == 1, err


def test_a_urdf_sweep_without_the_extra_names_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    cfg = write(tmp_path, '[controller]\nname = "SMC"\n[robot]\nname = "puma560"\n')
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "out")]) == 2
    assert "robot.name: a URDF robot needs the optional dependency 'pinocchio': pip install " \
           "'fosmc[urdf]'" in _err(capsys)  # fmt: skip


def test_a_negative_step_gets_the_range_error(capsys):
    assert main(["simulate", "--dt", "-1e-4", "--horizon", "0.01"]) == 2
    assert _err(capsys) == "fosmc: error: dt must lie in (0, inf), got -0.0001\n"
    assert main(["compare", "--dt", "-1e-4", "--horizon", "0.01", "--quiet"]) == 2


@pytest.fixture
def no_run(monkeypatch):
    """Fail if a closed loop is run: the checks must come first."""

    def refuse(*a, **k):
        raise AssertionError("the run started before the arguments were checked")

    monkeypatch.setattr(importlib.import_module("fosmc.simulation"), "simulate", refuse)
    monkeypatch.setattr(importlib.import_module("fosmc.experiments.compare"), "compare", refuse)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--robot", "panda", "--scenario", "1"], "--scenario does not apply with "
         "--robot"),
        (["simulate", "--plot", "{tmp}/no/such/folder/run.png"], "does not exist"),
        (["simulate", "--plot", "{tmp}/run.xyz"], "the suffix must be one of"),
        (["simulate", "--plot", "{tmp}"], "is a folder, not a file"),
        (["simulate", "--save", "{tmp}/no/such/run.npz"], "does not exist"),
        (["compare", "--out", "{tmp}/file.txt/sub"], "--out"),
        (["sweep", "{tmp}/cfg.toml", "--workers", "0"], "--workers must be >= 1"),
        (["sweep", "{tmp}/cfg.toml", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
         "--workers does not apply with --scheduler ADDRESS"),
        (["tune", "{tmp}/tune.toml", "--case", "1"], "--case applies to --fair only"),
    ],
)  # fmt: skip
def test_bad_options_are_refused_before_the_run(tmp_path, capsys, no_run, argv, message):
    write(tmp_path, SMALL_SWEEP.format(runs=1, horizon=0.01), "cfg.toml")
    write(tmp_path, SMALL_TUNE.format(horizon=0.01, trials=1), "tune.toml")
    (tmp_path / "file.txt").write_text("")
    args = [a.format(tmp=tmp_path) for a in argv] + ["--horizon", "0.01"] * (
        argv[0] in ("simulate", "compare"))  # fmt: skip
    assert main(args) == 2
    err = _err(capsys)
    assert err.startswith("fosmc: error: ") and message in err, err


def test_compare_with_another_scenario_on_a_six_joint_arm_is_refused(tmp_path, capsys, no_run):
    needs_ur5()
    assert main(["compare", "--robot", "ur5", "--scenario", "1", "--out", str(tmp_path)]) == 2
    assert "--scenario does not apply with --robot ur5" in _err(capsys)


def test_compare_says_which_robot_ran(tmp_path, capsys, monkeypatch):
    needs_ur5()
    compare_mod = importlib.import_module("fosmc.experiments.compare")
    seen = {}

    def fake_compare(case, **kw):
        seen["robot"] = kw["robot"]
        return [compare_mod.ComparisonRow("SMC", [0.0] * 6, 0.0, 0.0, 0.0, 0.0)], {}

    monkeypatch.setattr(compare_mod, "compare", fake_compare)
    monkeypatch.setattr(compare_mod, "write_comparison", lambda *a, **k: [])
    assert main(["compare", "--robot", "ur5", "--horizon", "0.1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    assert "ur5" in first.lower() and "PUMA" not in first and "joint sinusoid" in first, first
    assert seen["robot"].n_dof == 6


def test_the_header_names_the_gains_file(tmp_path, capsys):
    gains = write(tmp_path, '[controller]\nname = "SMC"\n[controller.gains]\nk = 25.0\n', "g.toml")
    assert main(["simulate", "--gains", str(gains), "--horizon", "0.01"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith(f"SMC (gains from {gains}) on the AKB PUMA 560"), first
    assert main(["simulate", "--gains", str(gains), "--controller", "AFoFxNTSM",
                 "--horizon", "0.01"]) == 2  # fmt: skip
    assert "--controller AFoFxNTSM does not apply with --gains" in _err(capsys)


def test_a_resumed_sweep_says_how_many_runs_were_done(tmp_path, capsys):
    cfg = write(tmp_path, SMALL_SWEEP.format(runs=1, horizon=0.01))
    argv = ["sweep", str(cfg), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]
    assert main(argv) == 0
    assert "resuming" not in _err(capsys)
    assert main(argv) == 0
    assert f"resuming: 2 of 2 runs already done in {tmp_path / 'out'}" in _err(capsys)


def test_tune_shows_progress(tmp_path, capsys):
    cfg = write(tmp_path, SMALL_TUNE.format(horizon=0.01, trials=2))
    assert main(["tune", str(cfg), "--out", str(tmp_path / "out")]) == 0
    err = _err(capsys)
    assert "fosmc tune" in err and "2/2" in err and "trial" in err, err
    assert main(["tune", str(cfg), "--out", str(tmp_path / "out"), "--trials", "3"]) == 0
    err = _err(capsys)
    assert f"resuming: 2 of 3 trials already done in {tmp_path / 'out' / 'tune.db'}" in err
    assert "3/3" in err


def _numba_style_interrupt(_args):
    """What numba raises when Ctrl-C lands while it unpickles a compiled function's constants."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as exc:
        raise SystemError("CPUDispatcher(...) returned a result with an exception set") from exc


def test_an_interrupt_wrapped_by_numba_is_an_interrupt(tmp_path, monkeypatch, capsys):
    from fosmc.cli import studies

    monkeypatch.setattr(studies, "_cmd_reproduce", _numba_style_interrupt)
    assert main(["reproduce", "--out", str(tmp_path / "r")]) == 130
    assert "interrupted; the output folder was left as it was" in _err(capsys)


def test_a_system_error_of_another_cause_is_not_hidden(tmp_path, monkeypatch):
    from fosmc.cli import studies

    def broken(_args):
        raise SystemError("a real bug")

    monkeypatch.setattr(studies, "_cmd_reproduce", broken)
    with pytest.raises(SystemError, match="a real bug"):
        main(["reproduce", "--out", str(tmp_path / "r")])


def test_a_damaged_tune_database_is_named_in_one_line(tmp_path, capsys):
    cfg = write(tmp_path, SMALL_TUNE.format(horizon=0.01, trials=2))
    out = tmp_path / "out"
    assert main(["tune", str(cfg), "--out", str(out)]) == 0
    (out / "tune.db").write_bytes(b"not a database " * 100)
    capsys.readouterr()
    assert main(["tune", str(cfg), "--out", str(out), "--trials", "3"]) == 2
    err = _err(capsys)  # and no traceback
    assert f"tune database {str(out / 'tune.db')!r}: file is not a database" in err, err
    assert "--restart" in err
