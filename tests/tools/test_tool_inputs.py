"""The tools on folders that are not what they read: one line, exit status 2, nothing written.

``tools/make_findings.py``, ``tools/readme_tables.py`` and
``tools/compare_realism.py`` read the JSON of ``fosmc reproduce`` and ``fosmc
realism`` folders. A missing, empty or foreign folder, a truncated or
non-UTF-8 file, the folder of the other command, JSON of another shape or
without the realistic condition each end in one line on stderr and status 2,
never a traceback; ``compare_realism`` refuses two studies that did not run the
same conditions, controllers, claims or settings (it compared what both had
and said nothing of the rest), and ``compare_runs`` an unknown revision. The
studies' JSON is made here by hand, in the shape the tools read, so that these
tests are fast.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _tool(name: str):
    """``tools/<name>.py``, imported from its file (tools are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MF, CR = _tool("make_findings"), _tool("compare_realism")
RT, RUNS = _tool("readme_tables"), _tool("compare_runs")


def _refused(main, argv: list[str], capsys) -> str:
    """The one line ``main(argv)`` printed on stderr as it exited with status 2."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err.strip()
    assert info.value.code == 2, err
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


def _dump(path: Path, data) -> None:
    path.write_text(json.dumps(data), encoding="utf-8")


# --- compare_realism -------------------------------------------------------------------------


def _realism(folder: Path, conditions=("ideal", "realistic"), seeds: int = 8) -> Path:
    """A finished full realism study's JSON, in the shape compare_realism reads."""
    folder.mkdir()
    cell = {"n_diverged": 0, "metrics": {"rms_steady": {"median": 1e-3}}}
    per = {c: {"verdict": "holds", "paper_verdict": "fails"} for c in conditions}
    _dump(folder / "realism.json", {
        "quick": False, "settings": {"seeds": seeds, "horizon": 20.0},
        "cells": {c: {"case2/AFoFxNTSM/paper": cell} for c in conditions},
        "verdicts": [{"key": "rms_case2", "per_condition": per}],
    })  # fmt: skip
    _dump(folder / "MANIFEST.json", {"command": "realism", "quick": False, "date": "2026-12-21"})
    return folder


def test_compare_realism_refuses_a_condition_of_one_study_only(tmp_path, capsys):
    a = _realism(tmp_path / "a")
    b = _realism(tmp_path / "b", conditions=("ideal",))
    assert CR.main([str(a), str(a)]) == 0
    capsys.readouterr()
    for x, y, side in ((a, b, "A"), (b, a, "B")):
        err = _refused(CR.main, [str(x), str(y)], capsys)
        assert f"conditions only in {side}: realistic" in err and "not rounding" in err, err


def test_compare_realism_refuses_studies_of_other_settings(tmp_path, capsys):
    a, b = _realism(tmp_path / "a"), _realism(tmp_path / "b", seeds=4)
    err = _refused(CR.main, [str(a), str(b)], capsys)
    assert "settings.seeds: 8 against 4" in err, err


def _set_json(name: str, data):
    def change(folder: Path) -> None:
        _dump(folder / name, data)

    return change


def _edit_realism(edit):
    def change(folder: Path) -> None:
        data = json.loads((folder / "realism.json").read_text(encoding="utf-8"))
        edit(data)
        _dump(folder / "realism.json", data)

    return change


CELL = ("cells", "ideal", "case2/AFoFxNTSM/paper")
REALISM_FAULTS = {
    "an empty object": (_set_json("realism.json", {}), "settings must be a JSON object"),
    "a list": (_set_json("realism.json", []), "holds a JSON list"),
    "the folder of fosmc reproduce": (
        _set_json("MANIFEST.json", {"command": "reproduce", "date": "2026-12-21"}),
        "the folder of fosmc reproduce, not of fosmc realism"),
    "a cell without its divergence count": (
        _edit_realism(lambda d: d["cells"]["ideal"]["case2/AFoFxNTSM/paper"].pop("n_diverged")),
        ".".join(CELL) + " must hold n_diverged"),
    "a median as a string": (
        _edit_realism(lambda d: d["cells"]["ideal"]["case2/AFoFxNTSM/paper"]["metrics"]
                      ["rms_steady"].update(median="0.001")),
        "rms_steady.median must be a number or null"),
    "a verdict without its conditions": (
        _edit_realism(lambda d: d["verdicts"][0].pop("per_condition")),
        "verdicts[0] must hold a key and per_condition"),
}  # fmt: skip


@pytest.mark.parametrize("fault", REALISM_FAULTS)
def test_compare_realism_refuses_a_foreign_study_in_one_line(fault, tmp_path, capsys):
    change, words = REALISM_FAULTS[fault]
    good, bad = _realism(tmp_path / "good"), _realism(tmp_path / "bad")
    change(bad)
    for argv in ([str(bad), str(good)], [str(good), str(bad)]):
        err = _refused(CR.main, argv, capsys)
        assert err.startswith("compare_realism: ") and words in err and str(bad) in err, err


# --- make_findings ---------------------------------------------------------------------------


def _reproduce_like(folder: Path) -> Path:
    """A folder with the top of a full reproduction's JSON, and nothing the pages read below it."""
    folder.mkdir()
    _dump(folder / "verdicts.json", {"quick": False, "verdicts": [], "settings": {},
                                     "fair_search": {}})  # fmt: skip
    _dump(folder / "report.json", {"quick": False, "blocks": []})
    _dump(folder / "MANIFEST.json", {"command": "reproduce", "quick": False, "date": "2026-12-21"})
    return folder


def _empty(folder: Path) -> Path:
    folder.mkdir()
    return folder


def _foreign(folder: Path) -> Path:
    folder.mkdir()
    (folder / "notes.txt").write_text("mine", encoding="utf-8")
    return folder


def _truncated(folder: Path) -> Path:
    _reproduce_like(folder)
    text = (folder / "verdicts.json").read_text(encoding="utf-8")
    (folder / "verdicts.json").write_text(text[: len(text) // 2], encoding="utf-8")
    return folder


def _not_utf8(folder: Path) -> Path:
    _reproduce_like(folder)
    (folder / "report.json").write_bytes(b'{"quick": false, "blocks": ["\xff"]}')
    return folder


def _of_realism(folder: Path) -> Path:
    _reproduce_like(folder)
    _dump(folder / "MANIFEST.json", {"command": "realism", "date": "2026-12-21"})
    return folder


OUT_FAULTS = {
    "a missing folder": (lambda f: f, "no such folder"),
    "an empty folder": (_empty, "no verdicts.json"),
    "a folder of other files": (_foreign, "no verdicts.json"),
    "a truncated verdicts.json": (_truncated, "verdicts.json is not the JSON"),
    "a report.json not in UTF-8": (_not_utf8, "report.json is not the JSON"),
    "the folder of fosmc realism": (_of_realism, "the folder of fosmc realism, not of fosmc "
                                                 "reproduce"),
    "JSON without what the pages read": (_reproduce_like, "does not hold what a full fosmc "
                                                          "reproduce of this fosmc writes"),
}  # fmt: skip


@pytest.mark.parametrize("fault", OUT_FAULTS)
def test_make_findings_refuses_a_folder_in_one_line_and_writes_nothing(fault, tmp_path, capsys):
    make, words = OUT_FAULTS[fault]
    out = make(tmp_path / "out")
    docs, readme = tmp_path / "docs", tmp_path / "README.md"
    readme.write_text("<!-- findings:start -->\nold\n<!-- findings:end -->\n", encoding="utf-8")
    before = readme.read_text(encoding="utf-8")
    argv = [str(out), "--docs", str(docs), "--readme", str(readme)]
    err = _refused(MF.main, argv, capsys)
    assert err.startswith("make_findings: ") and words in err and str(out) in err, err
    assert readme.read_text(encoding="utf-8") == before
    assert not (docs / "findings.md").exists() and not (docs / "realism.md").exists()


def test_make_findings_checks_the_realism_folder_before_it_writes_anything(tmp_path, capsys):
    out, docs = _reproduce_like(tmp_path / "out"), tmp_path / "docs"
    err = _refused(MF.main, [str(out), "--realism", str(tmp_path / "nowhere"), "--docs",
                             str(docs), "--no-readme"], capsys)  # fmt: skip
    assert "nowhere: no such folder" in err
    assert not docs.exists()


def test_make_findings_refuses_a_docs_file_and_a_missing_readme(tmp_path, monkeypatch, capsys):
    out = _reproduce_like(tmp_path / "out")
    monkeypatch.setattr(MF, "findings_page", lambda out, docs: "the page")  # past the folder
    (tmp_path / "docs-file").write_text("x", encoding="utf-8")
    err = _refused(MF.main, [str(out), "--docs", str(tmp_path / "docs-file"), "--no-readme"],
                   capsys)  # fmt: skip
    assert err.startswith(f"make_findings: --docs {tmp_path / 'docs-file'}: cannot make"), err
    docs, readme = tmp_path / "docs", tmp_path / "nowhere.md"
    err = _refused(MF.main, [str(out), "--docs", str(docs), "--readme", str(readme)], capsys)
    assert err.startswith(f"make_findings: {readme}: cannot read the README"), err
    assert not (docs / "findings.md").exists()


def test_the_realism_page_needs_the_realistic_condition(tmp_path, capsys):
    rz = tmp_path / "rz"
    rz.mkdir()
    _dump(rz / "realism.json", {"quick": False, "report": {"blocks": [["h1", "x"]]},
                                "conditions": [{"key": "ideal", "label": "ideal"}],
                                "settings": {"seeds": 8}})  # fmt: skip
    _dump(rz / "MANIFEST.json", {"command": "realism", "quick": False, "date": "2026-12-21"})
    with pytest.raises(SystemExit) as info:
        MF.realism_page(rz, tmp_path / "docs")
    err = capsys.readouterr().err.strip()
    assert info.value.code == 2 and "no 'realistic' condition" in err and str(rz) in err, err
    assert not (tmp_path / "docs" / "figures").exists()


# --- readme_tables and compare_runs ----------------------------------------------------------


@pytest.mark.parametrize("fault", ["a missing folder", "a folder of other files",
                                   "a truncated verdicts.json",
                                   "JSON without what the pages read"])  # fmt: skip
def test_readme_tables_refuses_a_folder_in_one_line(fault, tmp_path, capsys):
    make, _ = OUT_FAULTS[fault]
    out = make(tmp_path / "out")
    err = _refused(RT.main, [str(out)], capsys)
    assert err.startswith("readme_tables: ") and str(out) in err, err


def test_compare_runs_refuses_an_unknown_revision_in_one_line(capsys):
    err = _refused(RUNS.main, ["no-such-revision-of-fosmc"], capsys)
    assert err.startswith("compare_runs: no git revision 'no-such-revision-of-fosmc'"), err
