"""Publishing: whose folder it replaces, the staging folders a killed report leaves, full disks."""

import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from fosmc import _io
from fosmc.experiments.runs.publish import publish, restore_interrupted_swap


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (its relative path -> its bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip


KILLED = """
import os, signal, sys
from pathlib import Path
from fosmc.experiments.runs.publish import publish

def build(stage):
    (stage / "report.md").write_text("half a report")
    os.kill(os.getpid(), signal.SIGKILL)  # killed while reporting, no time to clean up

publish(Path(sys.argv[1]), build, {"study": "t"})
"""


def test_a_killed_report_leaves_a_staging_folder_that_the_next_one_removes(tmp_path):
    out = tmp_path / "study"
    proc = subprocess.run([sys.executable, "-c", KILLED, str(out)], capture_output=True,
                          timeout=120)  # fmt: skip
    assert proc.returncode == -9, proc.stderr
    (left,) = [p for p in tmp_path.iterdir() if p.name.startswith(".study.staging-")]
    # look-alikes that are not a dead fosmc's: a user's folder of the same pattern, a staging
    # folder whose maker still runs (this test's parent), and another folder's staging folder
    users = tmp_path / ".study.staging-abcd1234"
    users.mkdir()
    (users / "mine.txt").write_text("keep")
    alive = Path(tempfile.mkdtemp(dir=tmp_path, prefix=".study.staging-"))
    marker = json.loads((left / ".fosmc-staging").read_text())
    (alive / ".fosmc-staging").write_text(json.dumps(marker | {"pid": os.getppid()}))
    other = tmp_path / f".other.{left.name.split('.', 2)[2]}"
    left.rename(other)
    (tmp_path / left.name).mkdir()
    (tmp_path / left.name / ".fosmc-staging").write_text(json.dumps(marker))
    keep = {p.name: tree(p) for p in (users, alive, other)}

    publish(out, lambda stage: (stage / "report.md").write_text("whole report"), {"study": "t"})
    assert (out / "report.md").read_text() == "whole report"
    assert not (tmp_path / left.name).exists()  # the dead fosmc's staging folder is gone
    assert {p.name: tree(p) for p in (users, alive, other)} == keep  # nothing else is touched
    assert ".fosmc-staging" not in json.loads((out / "MANIFEST.json").read_text())["files"]
    assert not (out / ".fosmc-staging").exists()


class FullDisk:
    """A file object whose writes fail as on a full disk (the error names no file)."""

    def __init__(self, fh):
        self.fh = fh

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fh.close()

    def write(self, data):
        raise OSError(errno.ENOSPC, "No space left on device")


@pytest.fixture
def full_disk(monkeypatch):
    real = os.fdopen
    monkeypatch.setattr(_io.os, "fdopen", lambda fd, *a, **k: FullDisk(real(fd, *a, **k)))


def test_a_full_disk_names_the_file_not_written(tmp_path, full_disk):
    target = tmp_path / "report.md"
    with pytest.raises(OSError) as info:
        _io.atomic_write_text(target, "text")
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert str(target) in str(info.value) and "No space left" in str(info.value)
    assert list(tmp_path.iterdir()) == []  # no temporary left
    out = tmp_path / "study"
    with pytest.raises(OSError) as info:  # the manifest of a publication
        publish(out, lambda stage: None, {"study": "t"})
    assert info.value.errno == errno.ENOSPC
    assert Path(info.value.filename).name in {"MANIFEST.json", ".fosmc-staging"}
    assert Path(info.value.filename).name in str(info.value)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_full_disk_in_a_saver_that_takes_a_name_names_the_target(tmp_path):
    target = tmp_path / "trace.npz"

    def save(p: Path) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", str(p))  # names the temporary

    with pytest.raises(OSError) as info:
        _io.atomic_save_path(target, save)
    assert info.value.filename == str(target) and list(tmp_path.iterdir()) == []


def test_the_old_folder_a_killed_swap_left_is_removed_next_time(tmp_path, monkeypatch):
    out = tmp_path / "study"
    signed = {"producer": "fosmc", "command": "reproduce"}
    publish(out, lambda stage: (stage / "report.md").write_text("first"), signed)
    real = _io.shutil.rmtree

    def killed(path, *a, **k):
        if ".study.old-" in str(path):
            raise KeyboardInterrupt  # killed after the new folder is in place, before the old goes
        return real(path, *a, **k)

    monkeypatch.setattr(_io.shutil, "rmtree", killed)
    with pytest.raises(KeyboardInterrupt):
        publish(out, lambda stage: (stage / "report.md").write_text("second"), signed)
    monkeypatch.setattr(_io.shutil, "rmtree", real)
    assert (out / "report.md").read_text() == "second"
    (left,) = [p for p in tmp_path.iterdir() if p.name.startswith(".study.old-")]
    users = tmp_path / ".study.old-abcd1234" / "previous"  # a look-alike, not fosmc's
    users.mkdir(parents=True)
    (users / "MANIFEST.json").write_text('{"files": []}')
    publish(out, lambda stage: (stage / "report.md").write_text("third"), signed)
    assert not left.exists() and (users / "MANIFEST.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == [".study.old-abcd1234", "study"]


def _killed_between_the_renames(out: Path, monkeypatch, content: str) -> Path:
    """Publish ``content`` over ``out``, killed after ``out`` moved aside, before the new one."""
    real = _io.os.rename

    def rename(src, dst, *a, **k):
        if Path(dst) == out:
            raise KeyboardInterrupt  # the first rename (out -> .old/previous) is done
        return real(src, dst, *a, **k)

    monkeypatch.setattr(_io.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        publish(out, lambda stage: (stage / "report.md").write_text(content), SIGNED)
    monkeypatch.setattr(_io.os, "rename", real)
    assert not os.path.lexists(out)
    (old,) = [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.old-")]
    return old


SIGNED = {"producer": "fosmc", "command": "reproduce"}


def test_a_swap_killed_between_its_renames_is_put_back_by_the_next_run(tmp_path, monkeypatch):
    out = tmp_path / "study"
    publish(out, lambda stage: (stage / "report.md").write_text("first"), SIGNED)
    old = _killed_between_the_renames(out, monkeypatch, "second")
    assert (old / "previous" / "report.md").read_text() == "first"  # aside, not lost
    seen = []
    with pytest.warns(UserWarning, match=r"study was put back from \.study\.old-"):
        publish(out, lambda stage: seen.append((out / "report.md").read_text())
                or (stage / "report.md").write_text("third"), SIGNED)  # fmt: skip
    assert seen == ["first"]  # back in place before the new report was built
    assert (out / "report.md").read_text() == "third"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]


def test_only_one_signed_folder_of_ours_is_put_back(tmp_path, monkeypatch):
    out = tmp_path / "study"
    publish(out, lambda stage: (stage / "report.md").write_text("first"), SIGNED)
    old = _killed_between_the_renames(out, monkeypatch, "second")
    fake = tmp_path / ".study.old-abcd1234" / "previous"  # a look-alike, not signed by fosmc
    fake.mkdir(parents=True)
    (fake / "MANIFEST.json").write_text('{"files": []}')
    with pytest.warns(UserWarning, match="put back"):
        assert restore_interrupted_swap(out) == out  # the look-alike is not a candidate
    assert (out / "report.md").read_text() == "first" and not old.exists()
    assert restore_interrupted_swap(out) is None  # out is there: nothing to do
    assert (fake / "MANIFEST.json").is_file()
    shutil.rmtree(out)
    for name in (".study.old-aaaa1111", ".study.old-bbbb2222"):  # two candidates: ambiguous
        (tmp_path / name / "previous").mkdir(parents=True)
        (tmp_path / name / "previous" / "MANIFEST.json").write_text(json.dumps(SIGNED))
    assert restore_interrupted_swap(out) is None and not os.path.lexists(out)
