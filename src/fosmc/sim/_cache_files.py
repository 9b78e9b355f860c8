"""The loop cache's folders on disk: checked before use, measured, pruned and removed.

Symbolic links are never followed into: a folder is examined with ``stat``
(a link to another user's folder is refused as that folder), sizes are
summed with ``lstat``, and removal unlinks a link instead of its target.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from .._numba_env import unsafe


def checked_dir(path: Path) -> str | None:
    """Create ``path`` (mode 0700) if needed; why it cannot be used, or None.

    Parameters
    ----------
    path : Path
        The folder.
    """
    if not path.exists():
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    problem = unsafe(path)
    if problem is None and not os.access(path, os.W_OK | os.X_OK):
        problem = f"{path} is not writable"
    return problem


def bytes_under(folder: Path) -> int:
    """The bytes of the files under ``folder``; links are not followed, vanished files skipped.

    Parameters
    ----------
    folder : Path
        The folder.
    """
    size = 0
    for root, _dirs, files in os.walk(folder):  # does not follow links to folders
        for f in files:
            try:
                size += os.lstat(os.path.join(root, f)).st_size
            except OSError:
                pass
    return size


def remove_tree(path: Path) -> list[str]:
    """Remove ``path`` (a link is unlinked, not followed); one message per failure.

    Parameters
    ----------
    path : Path
        A folder or a link.
    """
    if path.is_symlink() or not path.is_dir():
        try:
            path.unlink()
        except OSError as exc:
            return [f"{path}: {exc.strerror}"]
        return []
    failed: list[str] = []

    def onexc(func, p, exc):
        exc = exc[1] if isinstance(exc, tuple) else exc  # onerror gives (type, value, tb)
        failed.append(f"{p}: {getattr(exc, 'strerror', None) or exc}")

    if sys.version_info >= (3, 12):
        shutil.rmtree(path, onexc=onexc)
    else:  # pragma: no cover - Python 3.11
        shutil.rmtree(path, onerror=onexc)
    if not failed and path.exists():
        failed.append(f"{path}: not removed")
    return failed


def prune(
    directory: Path,
    keep: Path,
    stale: Callable[[Path], bool | None] = lambda folder: None,
    most: int = 3,
) -> None:
    """Remove the stale ``loops-*`` folders of ``directory``.

    Parameters
    ----------
    directory : Path
        The cache folder.
    keep : Path
        The folder just made, never removed.
    stale : callable
        ``stale(folder)``: True if the folder belongs to this installation and
        its sources have changed (removed), False if it is current (kept), None
        if that cannot be told (another installation, an older fosmc).
    most : int, default 3
        Of the folders ``stale`` cannot tell about, how many of the newest to keep.
    """
    unknown = []
    for f in directory.glob("loops-*"):
        if f == keep or f.is_symlink() or not f.is_dir():
            continue
        verdict = stale(f)
        if verdict:
            shutil.rmtree(f, ignore_errors=True)
        elif verdict is None:
            unknown.append(f)
    unknown.sort(key=lambda f: f.stat().st_mtime, reverse=True)
    for f in unknown[most:]:
        shutil.rmtree(f, ignore_errors=True)


@dataclasses.dataclass(frozen=True)
class CacheInfo:
    """What the loop cache holds.

    Attributes
    ----------
    folder : Path or None
        The cache folder; None if caching is off (``FOSMC_CACHE_DIR``).
    loops : int
        Generated loops in it.
    size : int
        Bytes of its ``loops-*`` folders (symbolic links not followed).
    problem : str or None
        Why the folder is not used (:func:`unsafe`), or None.
    """

    folder: Path | None
    loops: int
    size: int
    problem: str | None


def folder_info(directory: Path | None) -> CacheInfo:
    """What the loop cache holds.

    Parameters
    ----------
    directory : Path or None
        The cache folder; None if caching is off.

    Returns
    -------
    CacheInfo
    """
    if directory is None:
        return CacheInfo(None, 0, 0, None)
    directory = Path(directory)
    if not directory.is_dir():
        return CacheInfo(directory, 0, 0, unsafe(directory) if directory.exists() else None)
    loops = sum(_generated(d) for d in directory.glob("loops-*") if not d.is_symlink())
    size = sum(bytes_under(d) for d in directory.glob("loops-*") if not d.is_symlink())
    return CacheInfo(directory, loops, size, unsafe(directory))


def _generated(folder: Path) -> int:
    """The generated loops in a ``loops-*`` folder: single runs and batches."""
    return sum(len(list(folder.glob(p))) for p in ("fosmc_loop_*.py", "fosmc_batch_*.py"))


@dataclasses.dataclass(frozen=True)
class Cleared:
    """What :func:`fosmc.sim.cache.clear` removed.

    Attributes
    ----------
    folders, loops, size : int
        The ``loops-*`` folders, generated loops and bytes removed.
    errors : list of str
        One message per path that could not be removed.
    """

    folders: int
    loops: int
    size: int
    errors: list[str]


def clear_folder(directory: Path | None) -> Cleared:
    """Remove the ``loops-*`` folders of the cache; other files are left alone.

    Parameters
    ----------
    directory : Path or None
        The cache folder; None (caching off) removes nothing.

    Returns
    -------
    Cleared
        A symbolic link named ``loops-*`` is removed, not followed.
    """
    folders = loops = size = 0
    errors: list[str] = []
    if directory is None:
        return Cleared(0, 0, 0, errors)
    directory = Path(directory)
    for sub in sorted(directory.glob("loops-*")):
        n = 0 if sub.is_symlink() else _generated(sub)
        b = 0 if sub.is_symlink() else bytes_under(sub)
        failed = remove_tree(sub)
        if failed:
            errors += failed
            continue
        folders, loops, size = folders + 1, loops + n, size + b
    return Cleared(folders, loops, size, errors)


def guard_cache(dispatcher, where: Path, warn_once: Callable, reason: Callable) -> None:
    """Make a damaged cache entry a miss (with a warning) instead of an error on every call.

    numba loads a cached loop at the first call of each signature; a
    truncated or corrupt ``.nbi`` or ``.nbc`` raises there (and again when it
    saves the new entry). Here such a load warns, empties the index (an
    atomic rewrite) and returns nothing, so that numba compiles the loop and
    writes a fresh entry; a failed save warns and is otherwise ignored.

    Parameters
    ----------
    dispatcher : numba dispatcher
        A loop compiled with ``cache=True``.
    where : Path
        Its ``__pycache__`` folder, for the messages.
    warn_once : callable
        ``warn_once(key, message)``: one warning per process and key.
    reason : callable
        ``reason(exc)``: an exception in a few words.
    """
    cache = getattr(dispatcher, "_cache", None)
    if cache is None or getattr(cache, "_fosmc_guarded", False):
        return
    load, save = cache.load_overload, cache.save_overload

    def safe_load(sig, target_context):
        try:
            return load(sig, target_context)
        except Exception as exc:
            warn_once(("damaged", str(where)), f"the loop cache in {where} is damaged "
                       f"({type(exc).__name__}: {exc}); the closed loop is compiled again and "
                       "its cache entry rewritten")  # fmt: skip
            try:
                cache.flush()
            except Exception:
                cache.disable()
            return None

    def safe_save(sig, data):
        try:
            save(sig, data)
        except Exception as exc:
            msg = (f"the loop cache in {where} cannot be written ({reason(exc)}); later "
                   "processes compile the loop again")  # fmt: skip
            warn_once(("unwritable", str(where)), msg)

    cache.load_overload, cache.save_overload = safe_load, safe_save
    cache._fosmc_guarded = True


def write_new(folder: Path, path: Path, text: str) -> None:
    """Create ``path`` with ``text`` atomically, never overwriting (numba keys on its stamp).

    Parameters
    ----------
    folder : Path
        The folder of ``path``, where the temporary file is made.
    path : Path
        The file; left as it is if it exists.
    text : str
        Its content.
    """
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.stem}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass
    finally:
        os.unlink(tmp)
