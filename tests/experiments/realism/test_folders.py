"""fosmc realism replaces only its own folder, and deletes no file it did not write."""

import json
import shutil
from pathlib import Path

import pytest

from fosmc.experiments.realism.study import RealismSettings, run_study

TINY = RealismSettings.quick(conditions=("ideal",), entries=("case2/AFoFxNTSM/paper",),
                             horizon=1.5)  # fmt: skip


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (its relative path -> its bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.startswith(".fosmc")}  # fmt: skip


def users_folder(out: Path, manifest: dict | None) -> dict[str, bytes]:
    out.mkdir(parents=True)
    (out / "notes.txt").write_text("my notes")
    (out / "data").mkdir()
    (out / "data" / "results.csv").write_text("a,b\n1,2\n")
    if manifest is not None:
        (out / "MANIFEST.json").write_text(json.dumps(manifest))
    return tree(out)


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A finished tiny realism study (its folder is copied by the tests, never changed)."""
    out = tmp_path_factory.mktemp("realism") / "study"
    run_study(out, TINY, scheduler="serial")
    return out


@pytest.mark.parametrize(
    "manifest",
    [{"files": ["notes.txt", "data"], "tool": "my own"},  # another tool's manifest
     {"fosmc": "0.1", "quick": True, "platform": {}, "date": "2026", "files": ["notes.txt"]}],
)  # fmt: skip
def test_a_folder_of_a_users_files_with_a_manifest_is_refused(tmp_path, manifest):
    out = tmp_path / "mine"
    before = users_folder(out, manifest)
    with pytest.raises(OSError, match=r"not of fosmc realism|did not write"):
        run_study(out, TINY, scheduler="serial")
    assert tree(out) == before


def test_the_folder_of_fosmc_reproduce_and_a_link_to_it_are_refused(tmp_path):
    out = tmp_path / "reproduced"
    out.mkdir()
    (out / "report.md").write_text("a reproduction")
    (out / "MANIFEST.json").write_text(json.dumps({
        "producer": "fosmc", "command": "reproduce", "fosmc": "0", "quick": True,
        "platform": {}, "date": "2026-12-21T00:00:00+00:00", "files": ["report.md"]}))  # fmt: skip
    before = tree(out)
    with pytest.raises(OSError, match="holds the output of fosmc reproduce"):
        run_study(out, TINY, scheduler="serial")
    link = tmp_path / "link"
    link.symlink_to(out)
    with pytest.raises(OSError, match="symbolic link"):
        run_study(link, TINY, scheduler="serial")
    assert tree(out) == before and link.is_symlink()


def test_restart_deletes_only_the_studys_files(tmp_path, study):
    out = tmp_path / "foreign"
    before = users_folder(out, None)
    (out / "realism-study.json").write_text('{"kind": "something else"}')
    before = tree(out)
    with pytest.raises(OSError, match=r"realism-study\.json that fosmc realism did not write"):
        run_study(out, TINY, scheduler="serial", restart=True)
    assert tree(out) == before
    own = tmp_path / "own"
    shutil.copytree(study, own)
    for extra in ("notes.txt", "runs/mine.txt", "traces/plot.npz"):
        (own / extra).write_text("a user's file")
        before = tree(own)
        with pytest.raises(OSError, match=f"did not write \\({extra}\\)"):
            run_study(own, TINY, scheduler="serial", restart=True)
        assert tree(own) == before
        (own / extra).unlink()
    record = (own / "realism-study.json").read_bytes()
    (own / "realism-study.json").write_text('{"mine": true}')  # in a signed folder too
    before = tree(own)
    with pytest.raises(OSError, match=r"realism-study\.json that fosmc realism did not write"):
        run_study(own, TINY, scheduler="serial", restart=True)
    assert tree(own) == before
    (own / "realism-study.json").write_bytes(record)
    r = run_study(own, TINY, scheduler="serial", restart=True)  # its own folder: restarted
    assert r["counts"]["executed"] == 1


def test_a_full_disk_is_one_line_that_names_the_file(tmp_path, monkeypatch, capsys):
    import errno
    import os

    from fosmc import _io
    from fosmc.cli import main

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    real = os.fdopen
    monkeypatch.setattr(_io.os, "fdopen", lambda fd, *a, **k: Full(real(fd, *a, **k)))
    out = tmp_path / "study"
    assert main(["realism", "--quick", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left on device" in err
    assert str(out / "realism-study.json") in err  # the file that could not be written


def test_the_command_line_touches_neither_a_link_nor_the_folder_of_reproduce(tmp_path, capsys):
    from fosmc.cli import main

    out = tmp_path / "reproduced"
    out.mkdir()
    (out / "report.md").write_text("a reproduction")
    (out / "MANIFEST.json").write_text(json.dumps(
        {"producer": "fosmc", "command": "reproduce", "files": ["report.md"]}))  # fmt: skip
    before, stamp = tree(out), out.stat().st_mtime_ns
    link = tmp_path / "link"
    link.symlink_to(out)
    assert main(["realism", "--quick", "--quiet", "--out", str(link)]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert main(["realism", "--quick", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds the output of fosmc reproduce" in err
    assert tree(out) == before and out.stat().st_mtime_ns == stamp  # not even a probe file


def test_the_engine_is_a_setting_in_the_fingerprint_only_when_not_the_default(capsys, tmp_path):
    from fosmc.cli import main
    from fosmc.experiments.realism import cli
    from fosmc.experiments.realism.study import config
    from fosmc.sim.many import ENGINES

    assert cli.ENGINES == ENGINES  # the parser's spelled-out choices
    with pytest.raises(SystemExit) as info:
        main(["realism", "--quick", "--engine", "gpu", "--out", str(tmp_path / "r")])
    assert info.value.code == 2 and "invalid choice: 'gpu'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown engine 'gpu'; valid values are 'simulate'"):
        RealismSettings(engine="gpu")
    st = RealismSettings.quick()
    conds, ents = st.selected_conditions(), st.selected_entries()
    assert "engine" not in config(st, conds, ents)  # a study of before the option resumes
    lanes = RealismSettings.quick(engine="lanes")
    assert config(lanes, conds, ents)["engine"] == "lanes"
    assert not (tmp_path / "r").exists()
