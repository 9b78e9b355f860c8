"""``fosmc drive tune`` and ``fosmc drive validate`` end to end, small (issue 25)."""

import json
import subprocess
import sys

import pytest

from fosmc.experiments.drive import fronts, summary
from fosmc.experiments.drive.heldout import VARIANTS


def _fosmc(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "fosmc.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=1800,
    )


def test_bad_arguments_are_refused_before_any_work(tmp_path):
    r = _fosmc("drive", "tune", "--trials", "1", "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert r.returncode != 0 and "--trials must be >= 2" in r.stderr
    assert not (tmp_path / "x").exists()
    r = _fosmc("drive", "tune", "--controllers", "PID", "--out", str(tmp_path / "y"), cwd=tmp_path)
    assert r.returncode != 0 and "no real-drive search space for 'PID'" in r.stderr
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    r = _fosmc(
        "drive", "validate", "--fronts", str(bad), "--out", str(tmp_path / "z"), cwd=tmp_path
    )
    assert r.returncode != 0 and "must be a JSON object" in r.stderr


@pytest.mark.slow
def test_a_quick_search_resumes_and_validates_end_to_end(tmp_path):
    out = tmp_path / "search"
    args = (
        "drive",
        "tune",
        "--quick",
        "--controllers",
        "STA",
        "ComputedTorquePD",
        "--out",
        str(out),
        "--quiet",
    )
    r = _fosmc(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    first = json.loads((out / "drive_fronts.json").read_text())
    # run again: both studies are found done, nothing is searched again, the fronts are equal
    r = _fosmc(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    again = json.loads((out / "drive_fronts.json").read_text())
    assert again["controllers"] == first["controllers"]
    data = summary.load_fronts(out / "drive_fronts.json")
    for name in ("STA", "ComputedTorquePD"):
        c = data["controllers"][name]
        assert c["n_trials"] == 12
        assert c["front"] and all(fronts.feasible(p) for p in c["front"])
        assert c["start"]["params"]["estimator"] == "difference"
        assert c["start"]["metrics"]["status"] == "ok"
    assert data["verdicts"] == []  # AFoFxNTSM was not searched: no claim is judged
    val = tmp_path / "val"
    r = _fosmc(
        "drive",
        "validate",
        "--quick",
        "--fronts",
        str(out / "drive_fronts.json"),
        "--out",
        str(val),
        "--quiet",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads((val / "heldout.json").read_text())["rows"]
    keys = {r["config"] for r in rows}
    assert {"AFoFxNTSM/paper", "ATDENTSM/paper-tde20"} <= keys
    assert len(rows) == len(keys) * len(VARIANTS)
    page = (val / "deploy.md").read_text()
    assert page.startswith("# What to deploy on a real PUMA 560")
    assert "| STA |" in page and (val / "figures" / "drive_fronts.png").stat().st_size > 1000


@pytest.mark.slow
def test_a_dask_cluster_finds_the_fronts_of_a_pool(tmp_path):
    fronts_of = {}
    for where in ("serial", "local"):
        out = tmp_path / where
        r = _fosmc("drive", "tune", "--quick", "--controllers", "ComputedTorquePD",
                   "--scheduler", where, "--out", str(out), "--quiet", cwd=tmp_path)  # fmt: skip
        assert r.returncode == 0, r.stderr
        fronts_of[where] = json.loads((out / "drive_fronts.json").read_text())["controllers"]
    assert fronts_of["local"] == fronts_of["serial"]


def test_every_option_of_drive_tune_reaches_the_settings():
    from fosmc.cli import build_parser
    from fosmc.experiments.drive.cli import settings

    args = build_parser().parse_args(["drive", "tune", "--trials", "7", "--seeds", "3",
                                      "--population", "4", "--seed", "5"])  # fmt: skip
    st = settings(args)
    assert (st.trials, st.seeds, st.population, st.seed) == (7, 3, 4, 5)
    quick = settings(build_parser().parse_args(["drive", "tune", "--quick", "--seed", "2"]))
    assert (quick.trials, quick.seed, quick.horizon) == (12, 2, 3.0)


def test_an_output_folder_that_is_a_link_or_another_commands_is_refused(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    r = _fosmc("drive", "tune", "--quick", "--out", str(link), cwd=tmp_path)
    assert r.returncode != 0 and "symbolic link" in r.stderr
    assert not any(real.iterdir())
    other = tmp_path / "other"
    other.mkdir()
    (other / "drive_fronts.json").write_text("{}")  # its output, without its record
    r = _fosmc("drive", "tune", "--quick", "--out", str(other), cwd=tmp_path)
    assert r.returncode != 0 and "no drive-search.json" in r.stderr, r.stderr
    assert sorted(p.name for p in other.iterdir()) == ["drive_fronts.json"]
