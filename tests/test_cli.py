"""The command line: one-line errors, non-zero exit, no traceback."""

import subprocess
import sys

from fosmc.cli import main


def test_soe_command_reports_the_fit(capsys):
    assert main(["soe", "0.9", "--dt", "1e-3", "--horizon", "2"]) == 0
    out = capsys.readouterr().out
    assert "exponentials P" in out and "max rel. difference" in out


def test_bad_value_is_a_one_line_error(capsys):
    assert main(["soe", "1.5"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fosmc: error: order") and "\n" not in err


def test_unknown_option_exits_non_zero_without_traceback():
    r = subprocess.run(
        [sys.executable, "-m", "fosmc.cli", "soe", "0.5", "--bogus"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and "unrecognized arguments" in r.stderr


def test_simulate_command_prints_metrics_and_writes_plot(tmp_path, capsys):
    png = tmp_path / "run.png"
    assert main(["simulate", "--scenario", "2", "--horizon", "0.5", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "RMS error (rad)" in out and "peak |tau|" in out
    assert png.stat().st_size > 10_000


def test_simulate_unknown_controller_is_a_one_line_error(capsys):
    assert main(["simulate", "--controller", "PID", "--horizon", "0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "unknown controller 'PID'; available:" in err and "\n" not in err


def test_compare_command(tmp_path, capsys):
    assert main(["compare", "--scenario", "1", "--horizon", "0.3", "--out", str(tmp_path),
                 "--quiet"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "| ATDENTSM |" in out and "| AFoFxNTSM |" in out
    assert (tmp_path / "compare_case1.md").exists()


def test_bounds_command(capsys):
    assert main(["bounds", "--controller", "FoFxNTSM"]) == 0
    out = capsys.readouterr().out
    from fosmc import control, theory

    ts1 = theory.settling_time_bound(control.FoFxNTSM.paper()).Ts1
    assert f"Ts1 (31) = T1 + T2        : {ts1:.6g} s" in out
    assert main(["bounds", "--controller", "SMC"]) == 2
    assert main(["bounds", "--xi-ratio", "1.5"]) == 2


def test_cache_command_lists_and_clears(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FOSMC_CACHE_DIR", str(tmp_path))
    loops = tmp_path / "loops-0123"
    (loops / "__pycache__").mkdir(parents=True)
    (loops / "fosmc_loop_0123_ab.py").write_text("x" * 1000)
    (loops / "__pycache__" / "fosmc_loop_0123_ab.nbc").write_bytes(b"y" * 2_000_000)
    (tmp_path / "unrelated.txt").write_text("keep me")
    assert main(["cache"]) == 0
    assert f"loop cache: {tmp_path} (1 loops, 2.0 MB)" in capsys.readouterr().out
    assert loops.exists()
    assert main(["cache", "--clear"]) == 0
    assert "cleared" in capsys.readouterr().out
    assert not loops.exists() and (tmp_path / "unrelated.txt").exists()
    monkeypatch.setenv("FOSMC_CACHE_DIR", "off")
    assert main(["cache"]) == 0
    assert "off" in capsys.readouterr().out
