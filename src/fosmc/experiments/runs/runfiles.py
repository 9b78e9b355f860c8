"""A sweep folder's records: the fingerprint in ``sweep.json`` and the hashed run files.

- ``out/<kind>.json`` (``sweep.json``, ``tune.json``) holds the resolved
  configuration and its fingerprint (a SHA-256 of it); a rerun with another
  configuration is refused with the keys that differ.
- Each ``out/runs/run-NNNNNN.json`` holds its row, the hash of its run's spec
  (the fingerprint and the spec) and a checksum of both; a stray, truncated,
  edited or foreign file is named in a :class:`SweepWarning` and never counted.

What the hashes protect against: the spec hash (the fingerprint and the spec)
refuses a file of another study or of another run, the checksum a file cut
short, damaged or edited by hand. Neither is a signature: both come from what
the folder holds, with no secret, so a row edited with its checksum
recomputed by :func:`run_file`'s rule is counted. The run files are as
trustworthy as their folder (``docs/architecture.md`` says why the format
stays as it is). The caller holds the folder's lock (:func:`fosmc._io.folder_lock`).
"""

from __future__ import annotations

import dataclasses
import json
import re
import warnings
from pathlib import Path
from typing import Any

from ..._io import atomic_write_text
from .ownership import check_study_folder, clear_study

__all__ = [
    "RUN_FORMAT",
    "ConfigChangedError",
    "SweepWarning",
    "check_fingerprint",
    "clear_folder",
    "config_dict",
    "differences",
    "digest",
    "fingerprint",
    "key_of",
    "read_meta",
    "remove_temps",
    "run_file",
    "scan_runs",
    "spec_hash",
    "warn_problems",
]

RUN_FORMAT = 3  # version of the run files' layout (3: a spec of one size for every robot)
_RUN_NAME = re.compile(r"run-(\d{6,})\.json")
_FIELD_KEYS = {
    "controller": "controller.name", "gains": "controller.gains", "grid": "axes",
    "random": "axes", "runs": "sweep.runs", "seed": "sweep.seed", "metrics": "sweep.metrics",
    "robot": "robot.name", "perturbation": "robot.perturbation", "viscous": "robot.viscous",
    "coulomb": "robot.coulomb", "scenario": "scenario.name",
}  # fmt: skip


class ConfigChangedError(ValueError):
    """An output folder holds the work of another configuration."""


class SweepWarning(UserWarning):
    """A file in a sweep folder is not a run of this sweep, or is damaged; it is not counted."""


def _canonical(obj: object) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True).encode()


def digest(obj: object) -> str:
    """SHA-256 of ``obj``'s canonical JSON (sorted keys, no spaces).

    Parameters
    ----------
    obj : object
        JSON data.

    Returns
    -------
    str
        The hex digest.
    """
    import hashlib

    return hashlib.sha256(_canonical(obj)).hexdigest()


def config_dict(sw: Any) -> dict:
    """The resolved description as plain JSON data (every field but ``source``).

    Parameters
    ----------
    sw : Sweep
        A validated sweep.

    Returns
    -------
    dict
        Field name -> JSON value (not the default engine: the fingerprint of before it).
    """
    skip = {"source"} | ({"engine"} if getattr(sw, "engine", None) == "simulate" else set())
    d = {f.name: getattr(sw, f.name) for f in dataclasses.fields(sw) if f.name not in skip}
    return json.loads(_canonical(d))


def fingerprint(sw: Any) -> str:
    """SHA-256 of the resolved description: equal for equal sweeps, whatever the file says.

    Parameters
    ----------
    sw : Sweep
        A validated sweep.

    Returns
    -------
    str
        The hex digest of :func:`config_dict`.
    """
    return digest(config_dict(sw))


def key_of(field: str) -> str:
    """The TOML key of a :class:`Sweep` field (``horizon`` -> ``scenario.horizon``).

    Parameters
    ----------
    field : str
        A field name of :class:`fosmc.experiments.sweep.config.Sweep`.

    Returns
    -------
    str
        The dotted TOML key.
    """
    return _FIELD_KEYS.get(field, f"scenario.{field}")


def differences(old: dict, new: dict) -> list[str]:
    """The keys of two resolved descriptions that differ, as ``key: old -> new``.

    Parameters
    ----------
    old, new : dict
        Two results of :func:`config_dict` (the stored one, and this run's).

    Returns
    -------
    list of str
        One line per field that differs, named by its TOML key (:func:`key_of`).
    """
    out = []
    for k in sorted(set(old) | set(new)):
        if old.get(k) != new.get(k):
            out.append(f"{key_of(k)}: {old.get(k)!r} -> {new.get(k)!r}")
    return out


def spec_hash(fp: str, spec: Any) -> str:
    """The hash of one run: the sweep's fingerprint and everything drawn for the run.

    Parameters
    ----------
    fp : str
        The sweep's fingerprint.
    spec : RunSpec
        The run.

    Returns
    -------
    str
        The hex digest.
    """
    return digest({"sweep": fp, "spec": dataclasses.asdict(spec)})


def read_meta(path: Path, kind: str) -> dict:
    """A folder's ``sweep.json`` or ``tune.json``.

    Parameters
    ----------
    path : Path
        The record's file.
    kind : {"sweep", "tune"}
        What it must be a record of.

    Returns
    -------
    dict
        The record.

    Raises
    ------
    ConfigChangedError
        If it is damaged or not a record of ``kind``.
    """
    try:
        meta = json.loads(path.read_bytes())
    except (OSError, ValueError) as exc:
        raise ConfigChangedError(f"{path} is damaged ({exc}); use --restart to start over, or "
                                 "choose another --out") from None  # fmt: skip
    if not (isinstance(meta, dict) and meta.get("kind") == kind and "fingerprint" in meta
            and isinstance(meta.get("config"), dict)):  # fmt: skip
        raise ConfigChangedError(f"{path} is not a fosmc {kind} record; use --restart to start "
                                 "over, or choose another --out")  # fmt: skip
    return meta


def check_fingerprint(out: Path, kind: str, config: dict, has_work: bool, what: str) -> bool:
    """Compare the folder's stored fingerprint with ``config``'s; write it if there is none.

    Parameters
    ----------
    out : Path
        The output folder (locked by the caller).
    kind : {"sweep", "tune"}
        The record, ``out/<kind>.json``.
    config : dict
        The resolved configuration (JSON data).
    has_work : bool
        Whether the folder holds results without which a missing record is fine.
    what : str
        The results, for the message ("runs", "trials").

    Returns
    -------
    bool
        True if the record was there and matches, False if it was written now.

    Raises
    ------
    ConfigChangedError
        If the stored configuration differs (the message lists the keys), or
        results are there without a record.
    ForeignFolderError
        If ``out`` is a symbolic link or another command's folder
        (:func:`~fosmc.experiments.runs.ownership.check_study_folder`).
    """
    check_study_folder(out, kind)
    path = out / f"{kind}.json"
    fp = digest(config)
    if path.exists() or path.is_symlink():
        meta = read_meta(path, kind)
        if meta["fingerprint"] == fp:
            return True
        diff = differences(meta["config"], config)
        shown = "; ".join(diff[:6]) + (f"; and {len(diff) - 6} more" if len(diff) > 6 else "")
        raise ConfigChangedError(
            f"{out} holds the {what} of a different configuration ({shown or 'fingerprint'}); "
            f"run with --restart to discard them and start over, or choose another --out"
        )
    if has_work:
        raise ConfigChangedError(
            f"{out} holds {what} but no {kind}.json (written by an older fosmc, or not by fosmc "
            f"{kind}), so they cannot be checked against this configuration; run with --restart "
            "to discard them, or choose another --out"
        )
    from ... import __version__

    meta = {"kind": kind, "fingerprint": fp, "fosmc": __version__, "config": config}
    atomic_write_text(path, json.dumps(meta, indent=1, allow_nan=True) + "\n")
    return False


def run_file(fp: str, spec: Any, row: dict) -> str:
    """The content of a run's file: its row, its spec's hash and a checksum of both.

    Parameters
    ----------
    fp : str
        The sweep's fingerprint.
    spec : RunSpec
        The run.
    row : dict
        Its row of the results table.

    Returns
    -------
    str
        The JSON text that :func:`scan_runs` reads back.
    """
    h = spec_hash(fp, spec)
    return json.dumps({"format": RUN_FORMAT, "spec": h, "row": row,
                       "sha256": digest({"spec": h, "row": row})}, allow_nan=True)  # fmt: skip


def _check_run(p: Path, i: int, total: int, expected: str) -> tuple[dict | None, str]:
    name = p.name
    if i >= total:
        return None, f"run {i} is not in this sweep, whose runs are 0-{total - 1}"
    if name != f"run-{i:06d}.json":
        return None, f"not the name of run {i} (run-{i:06d}.json)"
    if p.is_symlink() or not p.is_file():
        return None, "not a regular file"
    try:
        body = json.loads(p.read_bytes())
    except (OSError, ValueError) as exc:
        return None, f"truncated or unreadable ({type(exc).__name__}: {exc})"
    if not (isinstance(body, dict) and set(body) == {"format", "spec", "row", "sha256"}
            and isinstance(body["row"], dict)):  # fmt: skip
        return None, "not a run file of this fosmc version"
    if body["sha256"] != digest({"spec": body["spec"], "row": body["row"]}):
        return None, "edited: its checksum does not match its content"
    if body["spec"] != expected or body["row"].get("index") != i:
        return None, f"not run {i} of this sweep (its spec hash differs: another sweep's file)"
    return body["row"], ""


def scan_runs(out: Path, specs: list, fp: str) -> tuple[dict[int, dict], list[tuple[Path, str]]]:
    """The valid run files of ``out/runs`` for this plan, and the others with the reason.

    Parameters
    ----------
    out : Path
        The sweep's folder.
    specs : list of RunSpec
        The sweep's plan.
    fp : str
        The sweep's fingerprint.

    Returns
    -------
    good : dict of int to dict
        Run index -> its row.
    problems : list of (Path, str)
        The files not counted, and why.
    """
    d = out / "runs"
    good: dict[int, dict] = {}
    problems: list[tuple[Path, str]] = []
    if not d.is_dir():
        return good, problems
    for p in sorted(d.iterdir()):
        if p.name.startswith("."):  # our temporary files
            continue
        m = _RUN_NAME.fullmatch(p.name)
        if not m:
            problems.append((p, "not a run file (the name is not run-NNNNNN.json)"))
            continue
        i = int(m[1])
        expected = spec_hash(fp, specs[i]) if i < len(specs) else ""
        row, why = _check_run(p, i, len(specs), expected)
        if row is None:
            problems.append((p, why))
        else:
            good[i] = row
    return good, problems


def warn_problems(folder: Path, problems: list[tuple[Path, str]]) -> None:
    """Name the files not counted in one :class:`SweepWarning` (nothing if there are none).

    Parameters
    ----------
    folder : Path
        The sweep's folder, for the message.
    problems : list of (Path, str)
        The files not counted and why, as :func:`scan_runs` returns them.
    """
    if not problems:
        return
    shown = "; ".join(f"{p.name}: {why}" for p, why in problems[:5])
    more = f"; and {len(problems) - 5} more" if len(problems) > 5 else ""
    msg = (f"{folder}: {len(problems)} file(s) not counted ({shown}{more}); a run of the "
           "sweep whose file is bad is run again")  # fmt: skip
    warnings.warn(msg, SweepWarning, stacklevel=3)


def clear_folder(out: Path, kind: str | None = None) -> None:
    """Remove a folder's runs, traces, table and record (``restart``), and nothing else.

    See :func:`fosmc.experiments.runs.ownership.clear_study`: a link, another
    command's folder or a record that fosmc did not write is refused first,
    and only files of fosmc's layout are removed.

    Parameters
    ----------
    out : Path
        The sweep's folder; other files in it are kept.
    kind : str, optional
        The study's record (``"sweep"``); default the one the folder holds.
    """
    clear_study(out, kind)


def remove_temps(out: Path) -> None:
    """Remove the temporary files left by a killed run (the caller holds the folder's lock).

    Parameters
    ----------
    out : Path
        The sweep's folder.
    """
    for sub in ("runs", "traces"):
        for p in (out / sub).glob(".run-*"):
            p.unlink(missing_ok=True)
    for p in out.glob(".results.*"):
        p.unlink(missing_ok=True)
