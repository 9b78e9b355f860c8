"""Publishing a study's output folder whole: built in a staging folder, renamed into place.

Every study that writes a report (``fosmc reproduce``, ``fosmc realism``) does
it the same way (:func:`publish`): the report is built in a staging folder
beside the output folder, with the files it carries over from the old one
hard-linked into it; ``MANIFEST.json`` records what is in it and where it
came from; and the staging folder then replaces the output folder by two
renames. A reader never sees half a report, and a study killed while
reporting leaves the previous folder as it was, with no staging folder.

A study killed so hard that it could not remove its staging folder (SIGKILL,
a power cut) leaves it behind; the next :func:`publish` beside the same
folder removes it (:func:`remove_stale_stages`), but only if it is one of
fosmc's: its name is ``.<out>.staging-XXXXXXXX``, it holds fosmc's marker
file (there until the folder is in place), and the process that made it, on
this machine, is dead. A study killed between the two renames leaves no
output folder and the previous one aside; the next study of that folder puts
it back before it looks at it (:func:`restore_interrupted_swap`).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import re
import shutil
import socket
import tempfile
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from ..._io import atomic_write_text, swap_in

__all__ = ["MANIFEST", "STAGE_MARKER", "publish", "remove_stale_stages", "restore_interrupted_swap"]

MANIFEST = "MANIFEST.json"
STAGE_MARKER = ".fosmc-staging"  # in a staging folder while it is built: who is building it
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


def _alive(pid: int) -> bool:
    """Whether process ``pid`` of this machine exists (another user's counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # PermissionError: it exists
        return True
    return True


def _stale(stage: Path) -> bool:
    """Whether ``stage`` is a staging folder of fosmc's whose maker, on this machine, is dead."""
    if stage.is_symlink() or not stage.is_dir():
        return False
    marker = stage / STAGE_MARKER
    try:
        if stage.stat().st_uid != os.getuid() or marker.is_symlink() or not marker.is_file():
            return False
        who = json.loads(marker.read_bytes())
    except (OSError, ValueError):
        return False
    if not (isinstance(who, dict) and who.get("host") == socket.gethostname()
            and isinstance(who.get("pid"), int) and not isinstance(who["pid"], bool)):  # fmt: skip
        return False
    return who["pid"] != os.getpid() and not _alive(who["pid"])


def _signed_old(old: Path) -> bool:
    """Whether ``old`` holds only ``previous``, a signed fosmc folder, and is this user's."""
    if old.is_symlink() or not old.is_dir():
        return False
    try:
        if old.stat().st_uid != os.getuid() or [p.name for p in old.iterdir()] != ["previous"]:
            return False
        if (old / "previous").is_symlink():
            return False
        manifest = json.loads((old / "previous" / MANIFEST).read_bytes())
    except (OSError, ValueError):
        return False
    return isinstance(manifest, dict) and manifest.get("producer") == "fosmc"


def _stale_old(old: Path, out: Path) -> bool:
    """Whether ``old`` is the replaced folder of a swap killed before it removed it."""
    if not out.is_dir() or out.is_symlink():
        return False  # with no ``out``, a swap may be half-way (or was killed there): keep it
    return _signed_old(old)


def _old_folders(out: Path) -> list[Path]:
    """The folders beside ``out`` named as :func:`fosmc._io.swap_in` names a replaced one."""
    old = re.compile(rf"\.{re.escape(out.name)}\.old-[a-z0-9_]{{8}}")
    if not out.parent.is_dir():
        return []
    return [p for p in sorted(out.parent.iterdir()) if old.fullmatch(p.name)]


def restore_interrupted_swap(out: Path) -> Path | None:
    """Put back the folder that a swap killed between its two renames left aside.

    :func:`fosmc._io.swap_in` renames ``out`` to ``.<name>.old-XXXXXXXX/previous``
    and then the new folder to ``out``. Killed between the two, it leaves no
    ``out`` and the previous folder aside, so that a rerun would neither show
    nor resume from it. This renames it back, if ``out`` is absent (not even a
    link) and exactly one folder beside it is such a replaced folder of fosmc's
    (this user's, holding only ``previous``, whose ``MANIFEST.json`` names
    fosmc), with a :class:`UserWarning` that says so. Anything else is left as
    it is.

    Parameters
    ----------
    out : Path
        The output folder.

    Returns
    -------
    Path or None
        ``out`` if it was put back, else None.
    """
    if os.path.lexists(out):
        return None
    found = [p for p in _old_folders(out) if _signed_old(p)]
    if len(found) != 1:
        return None
    try:
        os.rename(found[0] / "previous", out)
    except OSError:  # another process put it back, or finished its own swap, first
        return None
    with contextlib.suppress(OSError):
        found[0].rmdir()
    warnings.warn(f"{out} was put back from {found[0].name}/previous, where a run killed while "
                  "replacing it had left it", UserWarning, stacklevel=2)  # fmt: skip
    return out


def remove_stale_stages(out: Path) -> list[Path]:
    """Remove the staging folders of ``out`` left by a killed fosmc, and nothing else.

    A folder beside ``out`` is removed only if its name is that of a staging
    folder of ``out`` (``.<name>.staging-`` and the 8 characters of
    :func:`tempfile.mkdtemp`), it is a real folder of this user, it holds
    fosmc's marker file (:data:`STAGE_MARKER`), and the process the marker
    names is of this machine and no longer runs. The folder that a swap
    replaced (``.<name>.old-XXXXXXXX/previous``, see :func:`fosmc._io.swap_in`)
    and was killed before removing is removed too, if ``out`` is in place and
    ``previous`` is a signed fosmc folder (its ``MANIFEST.json`` names fosmc).

    Parameters
    ----------
    out : Path
        The output folder.

    Returns
    -------
    list of Path
        The folders removed.
    """
    stage = re.compile(rf"\.{re.escape(out.name)}\.staging-[a-z0-9_]{{8}}")
    removed = []
    if not out.parent.is_dir():
        return removed
    olds = set(_old_folders(out))
    for p in sorted(out.parent.iterdir()):
        if (stage.fullmatch(p.name) and _stale(p)) or (p in olds and _stale_old(p, out)):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def publish(out: Path, build: Callable[[Path], R], manifest: dict[str, Any], *,
            carry: Sequence[str] = (), check: Callable[[], None] | None = None) -> R:  # fmt: skip
    """Build a study's folder in a staging folder and rename it into place as ``out``.

    Parameters
    ----------
    out : Path
        The output folder (its parent is created; the caller has checked that
        it may be replaced).
    build : callable
        ``build(stage) -> result`` writes the report into the folder ``stage``.
    manifest : dict
        The first entries of ``MANIFEST.json`` (a study's signature first:
        :func:`fosmc.experiments.runs.ownership.signature`); ``date`` (UTC) and
        ``files`` (the names in the folder) are added after them.
    carry : sequence of str
        Files or folders of ``out`` taken over into the new folder (the run
        files a report was built from).
    check : callable, optional
        Called once the new folder is built, just before it replaces ``out``
        (it raises to refuse: for instance, a file of someone else's appeared
        in ``out`` while the report was built).

    Returns
    -------
    object
        What ``build`` returned.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    restore_interrupted_swap(out)
    remove_stale_stages(out)
    stage = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.staging-"))
    try:
        marker = {"pid": os.getpid(), "host": socket.gethostname()}
        atomic_write_text(stage / STAGE_MARKER, json.dumps(marker) + "\n")
        _carry(out, stage, carry)
        result = build(stage)
        now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        names = sorted(p.name for p in stage.iterdir() if p.name != STAGE_MARKER)
        full = {**manifest, "date": now, "files": names}
        atomic_write_text(stage / MANIFEST, json.dumps(full, indent=1) + "\n")
        if check is not None:
            check()
        swap_in(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    with contextlib.suppress(FileNotFoundError):  # marked until it is in place
        (out / STAGE_MARKER).unlink()
    return result
