"""The one path by which a generated module of the loop cache reaches the disk and comes back.

:func:`generated_module` is shared by the single-run loops and ticks
(:mod:`fosmc.sim.cache`) and the batch loops (:mod:`fosmc.sim._batch_bind`), so
that the checks of a cache folder and of the file it imports (a regular file of
this user, whose text is the generated source) are written once.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import stat
import sys
from collections.abc import Callable
from pathlib import Path

from . import _cache_key
from ._cache_files import checked_dir, prune, write_new

__all__ = ["SOURCES", "generated_module"]

SOURCES = "SOURCES.json"  # beside a loops-<key> folder's modules: its sources' hashes


def generated_module(directory: Path, folder_name: str, name: str, src: str, deps: dict,
                     what: str, warn: Callable[[object, str], None]):  # fmt: skip
    """Write (once) and import a generated module of the loop cache; None if it cannot be used.

    The one path by which fosmc's generated modules (single-run loops, ticks,
    batch loops) reach the disk and come back: the folders are checked
    (:func:`~fosmc.sim._cache_files.checked_dir`), the sources recorded, old
    folders pruned; the module is written exclusively, and imported only if it
    is a regular file of this user whose text is the generated ``src``.
    Otherwise one warning says why, and the caller compiles ``what`` in memory.

    Parameters
    ----------
    directory : Path
        The cache folder.
    folder_name, name : str
        The ``loops-<key>`` folder and the module's name (:func:`fosmc.sim.cache.loop_name`).
    src : str
        The module's source.
    deps : dict
        The sources its key covers (recorded beside it).
    what : str
        What is compiled, for the warnings ("closed loop", "batch loop").
    warn : callable
        ``warn(key, message)``: one warning per key (``fosmc.sim.cache._warn_once``).

    Returns
    -------
    module or None
    """
    folder = directory / folder_name
    path = folder / f"{name}.py"
    problem = checked_dir(directory)
    if problem is None:
        new = not folder.exists()
        problem = checked_dir(folder)
        if problem is None:
            _record_sources(folder, deps)
            if new:
                prune(directory, keep=folder, stale=_stale, most=8)
    if problem is None:
        problem = checked_dir(folder / "__pycache__")
    if problem is not None:
        warn(("unsafe", problem), f"the loop cache is not used: {problem}; the {what} "
                   "is compiled in memory (fosmc cache shows the folder)")  # fmt: skip
        return None
    if not path.exists():
        write_new(folder, path, src)
    st = os.lstat(path)
    if stat.S_ISLNK(st.st_mode) or (hasattr(os, "geteuid") and st.st_uid != os.geteuid()):
        msg = (f"the loop cache is not used: {path} is a symbolic link or another user's file; "
               f"the {what} is compiled in memory")  # fmt: skip
        warn(("unsafe", str(path)), msg)
        return None
    if path.read_text(encoding="utf-8") != src:  # not ours (an edit by hand)
        msg = (f"{path} is not the module fosmc generates (edited?); the {what} is "
               "compiled in memory (fosmc cache --clear removes it)")  # fmt: skip
        warn(("edited", str(path)), msg)
        return None
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
    return module


def _record_sources(folder: Path, deps: dict[str, str]) -> None:
    """Write ``SOURCES.json`` (this installation's path and the sources' hashes) once."""
    if not (folder / SOURCES).exists():
        text = json.dumps({"root": str(_cache_key.ROOT), "sources": deps}, indent=1, sort_keys=True)
        write_new(folder, folder / SOURCES, text)


def _stale(folder: Path) -> bool | None:
    """Whether a folder of this installation is stale (a source changed); None if not ours."""
    try:
        record = json.loads((folder / SOURCES).read_text(encoding="utf-8"))
        root, sources = Path(record["root"]), dict(record["sources"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if root != _cache_key.ROOT:
        return None
    for rel, digest in sources.items():
        f = _cache_key.ROOT / rel
        try:
            if hashlib.sha256(f.read_bytes()).hexdigest() != digest:
                return True
        except OSError:
            return True
    return False
