"""numba's environment, set up before fosmc compiles anything (imported first by ``fosmc``).

Three things in the environment would otherwise end in a traceback, or worse:

- ``NUMBA_NUM_THREADS`` that is no positive integer (``0``) makes ``import
  numba`` itself fail. fosmc runs no threaded kernel: the variable is dropped,
  with one warning, before numba is imported.
- With no cache folder that numba can write (a read-only install and no home
  folder: "no locator available"), every ``@njit(cache=True)`` of fosmc fails at
  import. Such a kernel is then compiled in memory, in every process, with one
  :class:`CompileCacheWarning`.
- A ``NUMBA_CACHE_DIR`` that is not safe (another user's, or writable by
  others: numba's cache files are pickles, and loading one runs code) is not
  used for fosmc's kernels: they are compiled in memory, with one warning, as
  a ``FOSMC_CACHE_DIR`` of the same kind is refused (:func:`unsafe`).

``NUMBA_DISABLE_JIT=1`` leaves fosmc's compiled functions as Python ones; the
simulator and the runtimes need compiled ones, and :func:`require_jit` says so
in one line instead of a ``TypeError`` about a function.
"""

from __future__ import annotations

import os
import stat
import warnings
from pathlib import Path

__all__ = ["CompileCacheWarning", "jit_disabled", "require_jit", "unsafe"]


class CompileCacheWarning(UserWarning):
    """fosmc's compiled kernels cannot be cached on disk here: they compile in memory."""


def _threads() -> None:
    raw = os.environ.get("NUMBA_NUM_THREADS")
    if raw is None:
        return
    try:
        ok = int(raw) >= 1
    except ValueError:
        ok = False
    if not ok:
        del os.environ["NUMBA_NUM_THREADS"]
        msg = (f"NUMBA_NUM_THREADS={raw!r} is no number of threads (an integer >= 1); "
               "ignored (fosmc runs no threaded kernel)")  # fmt: skip
        warnings.warn(msg, RuntimeWarning, stacklevel=3)


_threads()  # before numba is imported: numba reads it at import, and fails on 0

from numba.core import caching, config, dispatcher  # noqa: E402 - after the variable is fixed

_WARNED: set = set()


def _warn_once(key: str, message: str) -> None:
    if key not in _WARNED:
        _WARNED.add(key)
        warnings.warn(message, CompileCacheWarning, stacklevel=4)


def unsafe(path: Path) -> str | None:
    """Why the cache folder ``path`` must not be used, or None if it is fine (or absent).

    A folder is refused if it is not a folder, is owned by another user, or
    can be written by its group or by others: numba's cache files are pickles,
    and loading one runs code.

    Parameters
    ----------
    path : Path
        The folder.

    Returns
    -------
    str or None
        The reason, or None.
    """
    try:
        st = os.stat(path)  # the target, if path is a symbolic link
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"{path} cannot be examined: {exc.strerror}"
    if not stat.S_ISDIR(st.st_mode):
        return f"{path} is not a folder"
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        return f"{path} is owned by another user (uid {st.st_uid})"
    if st.st_mode & 0o022:
        who = " and ".join(w for w, bit in (("its group", 0o020), ("others", 0o002))
                           if st.st_mode & bit)  # fmt: skip
        return f"{path} is writable by {who} (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _user_dir_problem(cache_path: str) -> str | None:
    """Why numba's cache path under ``NUMBA_CACHE_DIR`` is unsafe (the folder, then below it)."""
    root = Path(config.CACHE_DIR).expanduser().absolute()
    path = Path(cache_path).absolute()
    for folder in (root, *reversed([p for p in path.parents if root in p.parents]), path):
        problem = unsafe(folder)
        if problem is not None:
            return problem
    return None


def _ours(py_func) -> bool:
    """A function of fosmc, or of a loop module that fosmc generates (``fosmc_loop_*``)."""
    module = getattr(py_func, "__module__", None) or ""
    return module == "fosmc" or module.startswith(("fosmc.", "fosmc_loop_"))


_enable_caching = dispatcher.Dispatcher.enable_caching


def _guarded_enable_caching(self) -> None:
    """``Dispatcher.enable_caching``, but for fosmc's own kernels: no unsafe folder, no error."""
    if not _ours(self.py_func):
        return _enable_caching(self)
    try:
        _enable_caching(self)
    except RuntimeError as exc:  # "cannot cache function ...: no locator available"
        self._cache = caching.NullCache()
        _warn_once("no locator", f"fosmc's compiled kernels cannot be cached on disk here "
                   f"({exc}); they are compiled in memory in every process (set "
                   "NUMBA_CACHE_DIR to a private, writable folder)")  # fmt: skip
        return None
    if config.CACHE_DIR:
        problem = _user_dir_problem(self._cache._cache_path)
        if problem is not None:
            self._cache = caching.NullCache()
            _warn_once(f"unsafe {problem}", f"NUMBA_CACHE_DIR is not used for fosmc's compiled "
                       f"kernels: {problem}; they are compiled in memory (numba's cache files "
                       "are pickles: use a private folder, mode 0700)")  # fmt: skip
    return None


dispatcher.Dispatcher.enable_caching = _guarded_enable_caching


def jit_disabled() -> bool:
    """Whether numba's compiler is off (``NUMBA_DISABLE_JIT=1``).

    Returns
    -------
    bool
    """
    return bool(config.DISABLE_JIT)


def require_jit(what: str) -> None:
    """Raise a one-line ``RuntimeError`` if numba's compiler is off.

    Parameters
    ----------
    what : str
        What needs it, for the message ("the closed loop").

    Raises
    ------
    RuntimeError
        If ``NUMBA_DISABLE_JIT`` is set.
    """
    if jit_disabled():
        raise RuntimeError(f"{what} needs numba's compiler, which NUMBA_DISABLE_JIT=1 turns "
                           "off; unset NUMBA_DISABLE_JIT")  # fmt: skip
