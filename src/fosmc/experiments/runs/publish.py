"""Publishing a study's output folder whole: built in a staging folder, renamed into place.

Every study that writes a report (``fosmc reproduce``, ``fosmc realism``) does
it the same way (:func:`publish`): the report is built in a staging folder
beside the output folder, with the files it carries over from the old one
hard-linked into it; ``MANIFEST.json`` records what is in it and where it
came from; and the staging folder then replaces the output folder by two
renames. A reader never sees half a report, and a study killed while
reporting leaves the previous folder as it was, with no staging folder.
"""

from __future__ import annotations

import datetime
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from ..._io import atomic_write_text, swap_in

__all__ = ["MANIFEST", "publish"]

MANIFEST = "MANIFEST.json"
R = TypeVar("R")


def _carry(out: Path, stage: Path, names: Sequence[str]) -> None:
    """Hard-link (copy if need be) the files and folders ``names`` of ``out`` into ``stage``."""
    for name in names:
        src = out / name
        if src.is_file() and not src.is_symlink():
            shutil.copy2(src, stage / name)
            continue
        (stage / name).mkdir()
        for p in sorted(src.iterdir()) if src.is_dir() and not src.is_symlink() else ():
            if p.name.startswith(".") or not p.is_file() or p.is_symlink():
                continue
            try:
                os.link(p, stage / name / p.name)
            except OSError:
                shutil.copy2(p, stage / name / p.name)


def publish(out: Path, build: Callable[[Path], R], manifest: dict[str, Any], *,
            carry: Sequence[str] = ()) -> R:  # fmt: skip
    """Build a study's folder in a staging folder and rename it into place as ``out``.

    Parameters
    ----------
    out : Path
        The output folder (its parent is created; the caller has checked that
        it may be replaced).
    build : callable
        ``build(stage) -> result`` writes the report into the folder ``stage``.
    manifest : dict
        The first entries of ``MANIFEST.json``; ``date`` (UTC) and ``files``
        (the names in the folder) are added after them.
    carry : sequence of str
        Files or folders of ``out`` taken over into the new folder (the run
        files a report was built from).

    Returns
    -------
    object
        What ``build`` returned.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.staging-"))
    try:
        _carry(out, stage, carry)
        result = build(stage)
        now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        full = {**manifest, "date": now, "files": sorted(p.name for p in stage.iterdir())}
        atomic_write_text(stage / MANIFEST, json.dumps(full, indent=1) + "\n")
        swap_in(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return result
