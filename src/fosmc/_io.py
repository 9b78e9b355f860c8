"""Safe file writes: atomic, exclusive temporary files, output checks and folder locks.

Every file is written to a temporary file of a unique name, created
exclusively (``O_CREAT | O_EXCL | O_NOFOLLOW``) in the target's own folder,
and then renamed over the target, so that a reader never sees a half-written
file, two writers never share a temporary file, and a symbolic link planted
at the target or at a temporary name is replaced, never written through.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "FolderBusyError",
    "atomic_save_path",
    "atomic_savefig",
    "atomic_write",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "check_replaceable",
    "folder_lock",
    "swap_in",
]

LOCK_NAME = ".fosmc.lock"


class FolderBusyError(RuntimeError):
    """An output folder is locked by another running fosmc command."""


def _umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore (not thread-safe, but rare)
    os.umask(mask)
    return mask


def _temp(path: Path, suffix: str = ".tmp") -> tuple[int, str]:
    """A new temporary file beside ``path``: a unique name, created exclusively."""
    return tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)


def _temp_named(path: Path, suffix: str = ".tmp") -> tuple[int, str]:
    """:func:`_temp`, whose error (a full disk, a read-only folder) names ``path``."""
    try:
        return _temp(path, suffix)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _name_the_target(exc: BaseException, path: Path, tmp: str) -> None:
    """Raise ``exc`` again naming ``path`` if it is an OSError that names no file, or the temporary.

    A write that fails (``ENOSPC``: the disk is full) raises an OSError with no
    file name; the message the user sees must say which file was not written.
    """
    if isinstance(exc, OSError) and exc.errno is not None and exc.filename in (None, tmp):
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc


def atomic_write(path: str | Path, write: Callable[[IO[bytes]], Any]) -> Path:
    """Call ``write(fh)`` on a fresh temporary binary file, then rename it to ``path``.

    Parameters
    ----------
    path : path
        The target. A symbolic link there is replaced, not followed.
    write : callable
        Writes the content into the open file object it is given.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    fd, tmp = _temp_named(path)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes it 0600: give it ordinary permissions
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _name_the_target(exc, path, tmp)
        raise
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    return atomic_write(path, lambda fh: fh.write(data))


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_savefig(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """Save a matplotlib figure atomically, in the format its suffix names."""
    path = Path(path)
    fmt = path.suffix[1:].lower() or None
    return atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, **kwargs))


def atomic_save_path(path: str | Path, save: Callable[[Path], Any]) -> Path:
    """Atomically write ``path`` with a saver that needs a file *name*.

    ``save`` is called with the name of an exclusively created, empty
    temporary file of the same suffix in the same folder (for instance
    :meth:`fosmc.SimulationResult.save`, which gives the name to NumPy), and
    that file is then renamed to ``path``.
    """
    path = Path(path)
    fd, tmp = _temp_named(path, suffix=path.suffix)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        os.close(fd)
        save(Path(tmp))
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _name_the_target(exc, path, tmp)
        raise
    return path


def _probe(folder: Path, what: str) -> None:
    """Check that a file can be created in ``folder`` (and remove it)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".fosmc-write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OSError(f"{what}: cannot write in {str(folder)!r}: {exc.strerror}") from None


def check_output_file(path: str | Path, what: str, suffixes: tuple[str, ...] = ()) -> Path:
    """Check, before any work, that ``path`` can be written; return it as a Path.

    Parameters
    ----------
    path : path
        The file to be written later.
    what : str
        How to name it in messages, e.g. ``"--plot"``.
    suffixes : tuple of str
        If given, the suffixes (lower case, with the dot) the file may have.

    Raises
    ------
    ValueError
        If the suffix is not one of ``suffixes``.
    OSError
        If ``path`` is a folder, its folder does not exist, or no file can be
        created there.
    """
    p = Path(path)
    if p.is_dir():
        raise OSError(f"{what} {str(p)!r} is a folder, not a file")
    if suffixes and p.suffix.lower() not in suffixes:
        got = repr(p.suffix) if p.suffix else "none"
        raise ValueError(f"{what} {str(p)!r}: the suffix must be one of {', '.join(suffixes)}, "
                         f"got {got}")  # fmt: skip
    parent = p.parent
    if not parent.is_dir():
        raise OSError(f"{what} {str(p)!r}: the folder {str(parent)!r} does not exist")
    _probe(parent, f"{what} {str(p)!r}")
    return p


def check_output_dir(path: str | Path, what: str) -> Path:
    """Create the folder ``path`` if needed and check that files can be written there.

    Raises
    ------
    OSError
        If ``path`` is a file, cannot be created, or is not writable.
    """
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(f"{what} {str(p)!r}: cannot create the folder: {exc.strerror}") from None
    _probe(p, what)
    return p


@contextlib.contextmanager
def folder_lock(folder: str | Path, what: str) -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` for as long as the ``with`` block runs.

    The lock is ``flock`` on ``folder/.fosmc.lock``, so that it is released
    by the system when the holder dies, however it dies. A second holder is
    refused at once.

    Parameters
    ----------
    folder : path
        An existing folder.
    what : str
        Who holds it (``"fosmc sweep"``), recorded in the lock file for the
        message the next one gets.

    Raises
    ------
    FolderBusyError
        If another process holds the lock.
    OSError
        If the lock file cannot be opened (for instance, it is a symbolic link).
    """
    import fcntl

    folder = Path(folder)
    path = folder / LOCK_NAME
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise OSError(f"{path} is a symbolic link; remove it") from None
        raise OSError(f"cannot open the lock file {path}: {exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "fosmc command"
            raise FolderBusyError(
                f"{folder} is in use by another {holder}; wait for it to finish, or choose "
                "another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{what} (pid {os.getpid()})\n".encode(), 0)
        yield folder
    finally:
        os.close(fd)  # releases the lock (copies held by forked workers keep it until they exit)


def check_replaceable(out: Path, markers: tuple[str, ...], what: str) -> None:
    """Refuse an output folder that a finished run of ``what`` would wrongly replace whole.

    ``out`` may be absent, empty (but for fosmc's own ``.fosmc*`` lock and
    write-test files: any other file counts, a hidden one such as ``.git``
    too), or hold one of the ``markers`` files that a run of ``what`` leaves
    (its manifest, or the record of an unfinished run); a symbolic link or a
    file is refused.

    Parameters
    ----------
    out : Path
        The output folder.
    markers : tuple of str
        Names of files that show the folder is ``what``'s own.
    what : str
        The command, for the message (e.g. ``"fosmc reproduce"``).

    Raises
    ------
    OSError
        If ``out`` is a symbolic link, not a folder, or another command's files.
    """
    if out.is_symlink():
        raise OSError(f"output folder {str(out)!r} is a symbolic link; give a real folder")
    if not out.exists():
        return
    if not out.is_dir():
        raise OSError(f"output folder {str(out)!r} exists and is not a folder")
    names = [p.name for p in out.iterdir() if not p.name.startswith(".fosmc")]
    if names and not any((out / m).is_file() for m in markers):
        raise OSError(f"output folder {str(out)!r} holds files but no {' or '.join(markers)} "
                      f"of {what}; it would be replaced whole: choose an empty or new "
                      "folder")  # fmt: skip


def swap_in(stage: Path, out: Path) -> None:
    """Replace ``out`` by the finished folder ``stage`` (two renames; the old one goes last).

    Parameters
    ----------
    stage : Path
        The finished folder (made by ``tempfile.mkdtemp`` beside ``out``).
    out : Path
        The folder it replaces, if there is one.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)  # mkdtemp made it 0700
    if out.exists():
        old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
        os.rename(out, old / "previous")
        os.rename(stage, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(stage, out)
