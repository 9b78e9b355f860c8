"""Whose folder is it: a study replaces only a folder that it wrote, and nothing else.

``fosmc reproduce`` and ``fosmc realism`` publish their folder whole
(:func:`fosmc.experiments.runs.publish.publish`): the old folder is replaced
by a new one. So, before any work, :func:`check_own_folder` makes sure that
replacing it deletes no file that the command did not write. The folder
must be

- absent, or empty but for fosmc's own lock and write-test files; or
- signed by the same command: a ``MANIFEST.json`` that names fosmc and the
  command (:func:`signature`; an older fosmc's manifest, which names no
  command, is recognised by its keys), or, for a study not yet reported, the
  study's own record (``realism-study.json``); and it must hold nothing but
  what that signature lists (the manifest's ``files``, the record and the
  study's subfolders), each a real file or folder, not a symbolic link; in
  the study's subfolders (``runs/``, ``traces/``) only files of the names it
  writes.

Anything else is refused with the files that are not the command's, and
there is no option to force it: the user moves their files or chooses
another ``--out``. A symbolic link as the folder is refused, never followed.

The resumable studies (``fosmc sweep``, ``fosmc tune``, ``fosmc tune --fair``)
write beside other files and replace nothing whole, but
:func:`check_study_folder` keeps them out of a link and out of another
command's folder, and keeps ``--restart`` from deleting a record that is not
theirs.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path

__all__ = [
    "PRODUCER",
    "RECORDS",
    "ForeignFolderError",
    "check_own_folder",
    "check_study_folder",
    "clear_study",
    "signature",
]

PRODUCER = "fosmc"
MANIFEST = "MANIFEST.json"
# fosmc's own hidden files in a folder: its lock, its write test, the marker of a staged folder
_OURS_HIDDEN = re.compile(r"\.fosmc\.lock|\.fosmc-write-test-.*|\.fosmc-staging")
# the manifests of a fosmc older than the signature: the keys each command wrote (with and
# without the compile platform and the runs' platforms, recorded since 2026-12-16)
_LEGACY = {
    "reproduce": ({"fosmc", "quick", "platform", "date", "files"}, {"fosmc", "quick", "date",
                                                                    "files"}),
    "realism": ({"fosmc", "quick", "fingerprint", "platform", "run_platforms", "date", "files"},
                {"fosmc", "quick", "fingerprint", "platform", "date", "files"},
                {"fosmc", "quick", "fingerprint", "date", "files"}),
}  # fmt: skip
_SHOWN = 5


class ForeignFolderError(OSError):
    """An output folder holds files that the command did not write (or is a symbolic link)."""


def signature(command: str) -> dict[str, str]:
    """The first entries of a command's ``MANIFEST.json``: who wrote the folder.

    Parameters
    ----------
    command : str
        The subcommand (``"reproduce"``, ``"realism"``).

    Returns
    -------
    dict
        ``{"producer": "fosmc", "command": command}``.
    """
    return {"producer": PRODUCER, "command": command}


def _manifest_command(path: Path) -> tuple[str | None, list[str]]:
    """The command that wrote the manifest ``path`` (None: not fosmc) and its ``files``."""
    if path.is_symlink() or not path.is_file():
        return None, []
    try:
        m = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None, []
    if not isinstance(m, dict):
        return None, []
    files = m.get("files")
    if not (isinstance(files, list) and all(isinstance(f, str) for f in files)):
        return None, []
    if m.get("producer") == PRODUCER and isinstance(m.get("command"), str):
        return m["command"], files
    for command, layouts in _LEGACY.items():
        if set(m) in layouts and isinstance(m.get("fosmc"), str):
            return command, files
    return None, []


def _record_kind(path: Path) -> str | None:
    """The ``kind`` of a fosmc record (``realism-study.json``), or None if it is not one."""
    if path.is_symlink() or not path.is_file():
        return None
    try:
        meta = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None
    if isinstance(meta, dict) and "fingerprint" in meta and isinstance(meta.get("config"), dict):
        kind = meta.get("kind")
        return kind if isinstance(kind, str) else None
    return None


def _temporary_of(name: str, listed: set[str]) -> bool:
    """Whether ``name`` is fosmc's own hidden file, or an atomic write's temporary of ours."""
    if _OURS_HIDDEN.fullmatch(name):
        return True
    return any(name.startswith(f".{x}.") and name.endswith(".tmp") for x in listed)


def _foreign_in(folder: Path, pattern: re.Pattern[str], rel: str) -> list[str]:
    """The entries of one of the study's subfolders that are not files the study writes."""
    if folder.is_symlink() or not folder.is_dir():
        return [f"{rel} (not a folder of fosmc's)"]
    out = []
    for p in sorted(folder.iterdir()):
        ours = pattern.fullmatch(p.name) or p.name.startswith(".run-")
        if not ours or p.is_symlink() or not p.is_file():
            out.append(f"{rel}/{p.name}")
    return out


def _refuse(out: Path, what: str, names: list[str]) -> ForeignFolderError:
    shown = ", ".join(names[:_SHOWN]) + (f" and {len(names) - _SHOWN} more" if
                                         len(names) > _SHOWN else "")  # fmt: skip
    return ForeignFolderError(
        f"output folder {str(out)!r} holds files that {what} did not write ({shown}); it "
        "replaces its folder whole and never deletes files of others: move them out, or "
        "choose an empty or new folder"
    )


def check_own_folder(out: Path, command: str, *, record: str | None = None,
                     subfolders: Mapping[str, str] | None = None) -> None:  # fmt: skip
    """Refuse an output folder unless replacing it whole deletes only the command's files.

    Parameters
    ----------
    out : Path
        The output folder.
    command : str
        The subcommand whose folder it must be (``"reproduce"``, ``"realism"``).
    record : str, optional
        The study's record, written before its first report (``"realism-study.json"``,
        whose ``kind`` is its name without ``.json``): it signs a folder with no
        manifest yet.
    subfolders : mapping of str to str, optional
        The study's subfolders and the regular expression of the names of the
        files it writes there (``{"runs": r"run-\\d{6,}\\.json"}``).

    Raises
    ------
    ForeignFolderError
        If ``out`` is a symbolic link or not a folder, is signed by another
        command, or holds anything that the command did not write (the message
        names those files).
    """
    what = f"fosmc {command}"
    subs = {k: re.compile(v) for k, v in (subfolders or {}).items()}
    if out.is_symlink():
        raise ForeignFolderError(f"output folder {str(out)!r} is a symbolic link; {what} does "
                                 "not write through a link it did not make: give the real "
                                 "folder")  # fmt: skip
    if not out.exists():
        return
    if not out.is_dir():
        raise ForeignFolderError(f"output folder {str(out)!r} exists and is not a folder")
    names = sorted(p.name for p in out.iterdir() if not _OURS_HIDDEN.fullmatch(p.name))
    if not names:
        return
    allowed = {record, *subs} - {None}
    if (out / MANIFEST).exists() or (out / MANIFEST).is_symlink():
        by, files = _manifest_command(out / MANIFEST)
        if by is None:
            raise ForeignFolderError(
                f"output folder {str(out)!r} holds a MANIFEST.json that {what} did not write; "
                "it would be replaced whole: choose an empty or new folder")  # fmt: skip
        if by != command:
            raise ForeignFolderError(
                f"output folder {str(out)!r} holds the output of fosmc {by} (its MANIFEST.json), "
                f"not of {what}; {what} would replace it whole: choose another folder")  # fmt: skip
        allowed |= {MANIFEST, *files}
    elif record is None or not ((out / record).exists() or (out / record).is_symlink()):
        marks = " or ".join((MANIFEST, record) if record else (MANIFEST,))
        raise ForeignFolderError(
            f"output folder {str(out)!r} holds files but no {marks} of {what} "
            f"({', '.join(names[:_SHOWN])}); it would be replaced whole: choose an empty or "
            "new folder")  # fmt: skip
    if record is not None and ((out / record).exists() or (out / record).is_symlink()):
        if _record_kind(out / record) != record.removesuffix(".json"):  # signed folder or not
            raise ForeignFolderError(
                f"output folder {str(out)!r} holds a {record} that {what} did not write (not a "
                f"fosmc {record.removesuffix('.json')} record); choose an empty or new folder, "
                "or remove it if it is yours to remove")  # fmt: skip
    foreign = []
    for name in names:
        p = out / name
        if _temporary_of(name, allowed):
            continue
        if name not in allowed or p.is_symlink():
            foreign.append(name)
        elif name in subs:
            foreign += _foreign_in(p, subs[name], name)
        elif not p.is_file():
            foreign.append(f"{name}/")
    if foreign:
        raise _refuse(out, what, foreign)


# the records of the resumable studies (``out/<kind>.json``), by the command that writes them
RECORDS = {"sweep": "fosmc sweep", "tune": "fosmc tune", "fair-search": "fosmc tune --fair",
           "realism-study": "fosmc realism", "drive-search": "fosmc drive tune"}  # fmt: skip
_SIGNS = {"realism-study": "realism"}  # the record of a study that also signs a MANIFEST.json
# the files a resumable study writes beside its record: one without the record is not its own
_OUTPUTS = {"sweep": ("results.parquet", "results.csv"),
            "tune": ("tune.db", "best_gains.toml", "trials.csv", "history.png"),
            "drive-search": ("drive_fronts.json",)}  # fmt: skip


def check_study_folder(out: Path, kind: str, *, restart: bool = False) -> None:
    """Refuse a resumable study's output folder that is a link, or another command's.

    A resumable study (``fosmc sweep``, ``fosmc tune``, ``fosmc tune --fair``)
    writes its files into ``out`` beside any others, and never replaces it
    whole; but it must not write into a folder through a symbolic link, nor
    into another command's folder (a ``MANIFEST.json`` signed by another fosmc
    command, or another study's record), nor over the files it writes (its
    table, its database) when they are there without its record; and
    ``restart`` must not delete a record that is not its own.

    Parameters
    ----------
    out : Path
        The output folder (it may be absent).
    kind : str
        The study's record, ``out/<kind>.json`` (a key of :data:`RECORDS`).
    restart : bool
        The folder is about to be cleared: its record, if any, must be a fosmc
        record of ``kind``.

    Raises
    ------
    ForeignFolderError
        If ``out`` is a symbolic link, is another command's folder, holds the
        study's files without its record, or (with ``restart``) holds a record
        of ``kind`` that fosmc did not write.
    """
    what = RECORDS.get(kind, f"fosmc {kind}")
    if out.is_symlink():
        raise ForeignFolderError(f"output folder {str(out)!r} is a symbolic link; {what} does "
                                 "not write through a link it did not make: give the real "
                                 "folder")  # fmt: skip
    if not out.is_dir():
        return
    manifest = out / MANIFEST
    if manifest.exists() or manifest.is_symlink():
        by, _ = _manifest_command(manifest)  # another program's manifest is left alone
        if by is not None and by != _SIGNS.get(kind):
            raise ForeignFolderError(f"output folder {str(out)!r} holds the output of fosmc {by} "
                                     f"(its MANIFEST.json); {what} does not write into it: "
                                     "choose another folder")  # fmt: skip
    for other, name in RECORDS.items():
        if other != kind and _record_kind(out / f"{other}.json") == other:
            raise ForeignFolderError(f"output folder {str(out)!r} holds a study of {name} "
                                     f"({other}.json); {what} does not write into it: choose "
                                     "another folder")  # fmt: skip
    record = out / f"{kind}.json"
    runs = out / "runs"
    if not (record.exists() or record.is_symlink() or any(runs.glob("run-*.json"))):
        # (runs without a record: check_fingerprint's refusal; a planted link is replaced)
        theirs = [n for n in _OUTPUTS.get(kind, ()) if (out / n).is_file()
                  and not (out / n).is_symlink()]  # fmt: skip
        if theirs:
            raise ForeignFolderError(f"output folder {str(out)!r} holds {', '.join(theirs)} but no "
                                     f"{kind}.json: not written by {what} (or by a fosmc older "
                                     "than the record), so it would be overwritten; move it "
                                     "away, or choose another --out")  # fmt: skip
    if restart and (record.exists() or record.is_symlink()) and _record_kind(record) != kind:
        raise ForeignFolderError(f"{record} is not a record of {what}: --restart deletes only "
                                 f"files that {what} wrote; remove it yourself if it is yours "
                                 "to remove, or choose another --out")  # fmt: skip


def _is_run_file(p: Path) -> bool:
    """Whether ``p`` is a run file of fosmc's layout (a regular file with its four keys)."""
    if p.is_symlink() or not p.is_file():
        return False
    try:
        body = json.loads(p.read_bytes())
    except (OSError, ValueError):
        return False
    return isinstance(body, dict) and set(body) == {"format", "spec", "row", "sha256"}


def clear_study(out: Path, kind: str | None = None) -> None:
    """Remove a resumable study's runs, traces, table and record (``restart``), and nothing else.

    The folder is checked first (:func:`check_study_folder`, with ``restart``):
    a link, another command's folder, a realism study's, or a record of
    ``kind`` that fosmc did not write is refused, and nothing is removed. Then
    only files of fosmc's layout are removed: a ``runs/run-*.json`` that is
    not a run file stays, and so does a table beside a record that is not a
    sweep's.

    Parameters
    ----------
    out : Path
        The sweep's folder; other files in it are kept.
    kind : str, optional
        The study's record (``"sweep"``); default the one record of a
        resumable study that the folder holds, if any.

    Raises
    ------
    ForeignFolderError
        If the folder may not be cleared (nothing is removed).
    """
    if (out / "realism-study.json").exists():  # a realism study clears its own folder
        raise ForeignFolderError(f"output folder {str(out)!r} holds a study of fosmc realism "
                                 "(realism-study.json); choose another folder")  # fmt: skip
    if kind is None:
        held = [k for k in RECORDS if (out / f"{k}.json").exists()]
        kind = held[0] if len(held) == 1 else "sweep"
    check_study_folder(out, kind, restart=True)
    for p in (out / "runs").glob("run-*.json"):
        if _is_run_file(p):
            p.unlink(missing_ok=True)
    for sub, pattern in (("runs", ".run-*"), ("traces", "run-*.npz"), ("traces", ".run-*")):
        for p in (out / sub).glob(pattern):
            if not p.is_dir():
                p.unlink(missing_ok=True)
    if kind == "sweep" and (out / "sweep.json").exists():  # the table is a sweep's
        for name in ("results.parquet", "results.csv"):
            (out / name).unlink(missing_ok=True)
    (out / f"{kind}.json").unlink(missing_ok=True)
