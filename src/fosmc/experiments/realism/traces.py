"""The traces of the realism study: decimated time series of the traced runs, for the figures.

A trace is ``traces/run-NNNNNN.npz`` (a NumPy ``.npz``: ``time``, ``error``,
``tau``, ``tau_max``) and ``run``, the JSON of the run it belongs to: its spec
(index, condition, controller, replicate, seed) and the study's fingerprint.
The same run gives the same bytes whenever it ran (NumPy writes no clock
into the archive), so a resumed study equals an uninterrupted one, file for
file. :func:`load_trace` reads it back only if it is a readable trace of
that very run of that very study; a truncated, foreign or swapped file is a
:class:`TraceError` that names the file.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import atomic_write

__all__ = ["ARRAYS", "TraceError", "identity", "load_trace", "save_trace", "trace_path"]

ARRAYS = ("time", "error", "tau", "tau_max")


class TraceError(ValueError):
    """A trace file is unreadable, or not the trace of the run it is read for."""


def identity(spec: Any, study: str) -> dict:
    """What a trace records of its run: the spec's fields and the study's fingerprint.

    Parameters
    ----------
    spec : RunSpec
        The run.
    study : str
        The study's fingerprint.

    Returns
    -------
    dict
        ``{"study": study, "index": ..., "condition": ..., ...}``.
    """
    return {"study": study, **dataclasses.asdict(spec)}


def trace_path(folder: Path, spec: Any) -> Path:
    """The trace file of a run, ``folder/run-NNNNNN.npz``.

    Parameters
    ----------
    folder : Path
        The study's ``traces`` folder.
    spec : RunSpec
        The run.

    Returns
    -------
    Path
    """
    return folder / f"run-{spec.index:06d}.npz"


def save_trace(path: Path, spec: Any, study: str, arrays: dict[str, np.ndarray]) -> Path:
    """Write a run's trace atomically, with the record of its run.

    Parameters
    ----------
    path : Path
        The file (:func:`trace_path`).
    spec : RunSpec
        The run.
    study : str
        The study's fingerprint.
    arrays : dict
        ``time``, ``error``, ``tau`` and ``tau_max``.

    Returns
    -------
    Path
        ``path``.
    """
    run = np.array(json.dumps(identity(spec, study), sort_keys=True))
    data = {**{k: np.asanyarray(arrays[k]) for k in ARRAYS}, "run": run}
    return atomic_write(path, lambda fh: np.savez(fh, allow_pickle=False, **data))


def load_trace(path: Path, spec: Any, study: str) -> dict[str, np.ndarray] | None:
    """A run's trace, checked to be that run's; None if there is none.

    Parameters
    ----------
    path : Path
        The file.
    spec : RunSpec
        The run it must be the trace of.
    study : str
        The study's fingerprint it must record.

    Returns
    -------
    dict or None
        ``time``, ``error``, ``tau``, ``tau_max``; None if the file does not exist.

    Raises
    ------
    TraceError
        If the file is a symbolic link or not a file, is truncated or not a
        ``.npz``, lacks an array, or records another run or another study.
    """
    if not (path.exists() or path.is_symlink()):
        return None
    if path.is_symlink() or not path.is_file():
        raise TraceError(f"trace {path}: not a regular file")
    try:
        with open(path, "rb") as fh:
            d = np.load(fh, allow_pickle=False)
            if not isinstance(d, np.lib.npyio.NpzFile):
                raise TraceError(f"trace {path}: not a .npz archive (a single array)")
            with d:
                missing = [k for k in (*ARRAYS, "run") if k not in d.files]
                if missing:
                    raise TraceError(f"trace {path}: not a trace of fosmc realism (no "
                                     f"{', '.join(missing)})")  # fmt: skip
                got = {k: d[k] for k in (*ARRAYS, "run")}
    except TraceError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise TraceError(f"trace {path}: truncated or unreadable ({type(exc).__name__}: "
                         f"{exc})") from None  # fmt: skip
    try:
        run = json.loads(str(got.pop("run")))
    except ValueError:
        run = None
    want = identity(spec, study)
    if run != want:
        who = (f"run {run.get('index')} ({run.get('condition')}, {run.get('entry')})"
               if isinstance(run, dict) else "no run")  # fmt: skip
        other = " of another study" if isinstance(run, dict) and run.get("study") != study else ""
        raise TraceError(f"trace {path}: records {who}{other}, not run {spec.index} "
                         f"({spec.condition}, {spec.entry}) of this study")  # fmt: skip
    n = got["time"].shape[0] if got["time"].ndim == 1 else -1
    if n < 1 or any(got[k].ndim != 2 or got[k].shape[0] != n for k in ("error", "tau")):
        raise TraceError(f"trace {path}: its arrays do not fit together (time {got['time'].shape}, "
                         f"error {got['error'].shape}, tau {got['tau'].shape})")  # fmt: skip
    return got
