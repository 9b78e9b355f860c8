"""The findings pages are made from the studies' JSON, never from their Markdown.

``tools/make_findings.py`` builds ``docs/findings.md`` and ``docs/realism.md``
from the output folders of ``fosmc reproduce`` and ``fosmc realism``. It reads
``verdicts.json``, ``report.json``, ``realism.json`` and ``MANIFEST.json``:
the reports' blocks and the unrounded numbers, never the ``.md`` (or ``.html``,
``.csv``) that the package wrote. These tests run a small realism study (a few
seconds) and check that its JSON holds its whole report, that the tool renders
those blocks as the study does, and that the realism page made from a copy of
the folder that holds only its JSON and figures is the page made from the
whole folder. The same check on both full studies, the findings page
included, is ``tests/test_findings_current.py`` (slow).
"""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

from fosmc.experiments.realism import figures as fg
from fosmc.experiments.realism.study import RealismSettings, run_study
from fosmc.experiments.report import render_html, render_markdown

ROOT = Path(__file__).resolve().parents[1]
ENTRIES = ("case2/AFoFxNTSM/paper", "case2/ATDENTSM/paper")
SMALL = RealismSettings.quick(conditions=("ideal", "realistic"), entries=ENTRIES, horizon=1.5)


def _tool():
    """``tools/make_findings.py``, imported from its file (tools are not a package)."""
    spec = importlib.util.spec_from_file_location(
        "make_findings", ROOT / "tools" / "make_findings.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def json_only(src: Path, dest: Path) -> Path:
    """A copy of an output folder that holds only its JSON files and its figures."""
    dest.mkdir(parents=True)
    for p in src.iterdir():
        if p.is_file() and p.suffix in (".json", ".png"):
            shutil.copyfile(p, dest / p.name)
    assert not list(dest.glob("*.md")) and list(dest.glob("*.json"))
    return dest


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A small quick realism study: two controllers, the ideal and the realistic PUMA."""
    out = tmp_path_factory.mktemp("realism") / "rz"
    run_study(out, SMALL, workers=1)
    return out


def test_the_realism_json_holds_the_whole_report(study):
    data = json.loads((study / "realism.json").read_text(encoding="utf-8"))
    blocks, title = data["report"]["blocks"], data["report"]["title"]
    assert render_markdown(blocks) == (study / "realism.md").read_text(encoding="utf-8")
    assert render_html(blocks, title) == (study / "realism.html").read_text(encoding="utf-8")


def test_the_tool_renders_the_blocks_as_the_study_does(study):
    mf = _tool()
    blocks = json.loads((study / "realism.json").read_text(encoding="utf-8"))["report"]["blocks"]
    assert mf.render(blocks, set()) == render_markdown(blocks)
    sec = mf.sections(blocks)
    assert list(sec) == [b[1] for b in blocks if b[0] == "h2"]
    assert sum(len(v) for v in sec.values()) == sum(b[0] not in ("h1", "h2") for b in blocks) - 1
    shifted = mf.render(blocks[1:], {fg.HEATMAP}, shift=1)
    assert f"]({fg.HEATMAP})" in render_markdown(blocks)
    assert f"](figures/{fg.HEATMAP})" in shifted and f"]({fg.HEATMAP})" not in shifted
    assert "\n### " in shifted and "\n## " not in shifted


def test_the_realism_page_is_made_from_the_json_alone(study, tmp_path, monkeypatch):
    # the page takes a full study; this small one stands in for it, marked full
    whole = tmp_path / "whole"
    shutil.copytree(study, whole)
    path = whole / "realism.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    path.write_text(json.dumps(data | {"quick": False}), encoding="utf-8")
    bare = json_only(whole, tmp_path / "bare")
    mf = _tool()
    from_whole = mf.realism_page(whole, tmp_path / "docs_whole")
    from_json = mf.realism_page(bare, tmp_path / "docs_json")
    assert from_json == from_whole
    assert "realism_heatmap.png" in from_json and "| controller | steady RMS, rad |" in from_json
    assert (tmp_path / "docs_json" / "figures" / fg.HEATMAP).is_file()
