"""fosmc reproduce replaces only its own folder, and deletes no file it did not write."""

import importlib
import json
from pathlib import Path

import pytest

from fosmc.cli import main
from fosmc.experiments.realism.study import RealismSettings, run_study
from fosmc.experiments.reproduce.settings import ReproduceSettings
from fosmc.experiments.reproduce.study import reproduce

QUICK = ReproduceSettings.quick()
TINY = RealismSettings.quick(conditions=("ideal", "model_20"),
                             entries=("case2/AFoFxNTSM/paper",), horizon=1.5)  # fmt: skip
study_module = importlib.import_module("fosmc.experiments.reproduce.study")


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (its relative path -> its bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and not p.name.startswith(".fosmc")}  # fmt: skip


@pytest.fixture
def stub(monkeypatch):
    """The reproduction's work replaced by one file (the folder logic is what is tested)."""

    def into(stage, st, tick):
        (stage / "report.md").write_text("a reproduction")
        return {}

    monkeypatch.setattr(study_module, "_reproduce_into", into)


@pytest.fixture(scope="module")
def realism(tmp_path_factory) -> Path:
    """A finished small realism study, the folder of the other command."""
    out = tmp_path_factory.mktemp("realism") / "study"
    run_study(out, TINY, scheduler="serial")
    return out


@pytest.mark.parametrize(
    "legacy", [(), ("producer", "command"), ("producer", "command", "platform", "run_platforms")]
)
def test_a_realism_study_and_a_link_to_it_are_refused(realism, tmp_path, stub, legacy):
    if legacy:  # the manifest of a fosmc older than the signature (and the platform record)
        m = json.loads((realism / "MANIFEST.json").read_text())
        m = {k: v for k, v in m.items() if k not in legacy}
        (realism / "MANIFEST.json").write_text(json.dumps(m))
    before = tree(realism)
    assert sum(n.startswith("runs/run-") for n in before) == 3
    with pytest.raises(OSError, match="holds the output of fosmc realism"):
        reproduce(realism, QUICK)
    link = tmp_path / "link"
    link.symlink_to(realism)
    with pytest.raises(OSError, match="symbolic link"):
        reproduce(link, QUICK)
    assert tree(realism) == before and link.is_symlink()


def test_a_users_files_are_never_deleted(tmp_path, stub):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    (out / "data").mkdir()
    (out / "data" / "results.csv").write_text("a,b\n1,2\n")
    (out / "MANIFEST.json").write_text('{"files": ["notes.txt"]}')  # someone else's manifest
    before = tree(out)
    with pytest.raises(OSError, match=r"MANIFEST\.json that fosmc reproduce did not write"):
        reproduce(out, QUICK)
    assert tree(out) == before
    own = tmp_path / "own"
    reproduce(own, QUICK)  # its own folder, then a user's file put into it
    (own / "notes.txt").write_text("my notes")
    before = tree(own)
    with pytest.raises(OSError, match=r"did not write \(notes\.txt\)"):
        reproduce(own, QUICK)
    assert tree(own) == before
    (own / "notes.txt").unlink()
    reproduce(own, QUICK)  # only its own files: replaced
    manifest = json.loads((own / "MANIFEST.json").read_text())
    assert manifest["producer"] == "fosmc" and manifest["command"] == "reproduce"


def test_the_command_line_refuses_a_realism_study(realism, capsys, stub):
    before = tree(realism)
    assert main(["reproduce", "--quick", "--quiet", "--out", str(realism)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds the output of fosmc realism" in err
    assert tree(realism) == before
