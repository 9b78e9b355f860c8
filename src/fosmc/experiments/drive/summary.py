"""The data of a real-drive search: each controller's front, convergence and choices.

:func:`summarize` turns the studies' records into the JSON-ready data that
``fosmc drive tune`` writes as ``drive_fronts.json`` (and that the package
ships in ``fosmc/experiments/drive/data/``); :func:`load_fronts` reads it back,
checked.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

from ... import __version__
from . import space as sp
from .fronts import REFERENCE, RULES, choose, convergence, feasible, front
from .trial import OBJECTIVES, DriveSettings

__all__ = ["bound_share", "load_fronts", "load_heldout", "shipped_repeats", "slim", "summarize"]


def slim(rec: dict, seeds: bool = False) -> dict:
    """A record with its metrics' numbers only (each seed's row kept if ``seeds``).

    Parameters
    ----------
    rec : dict
        A trial record.
    seeds : bool
        Keep the per-seed rows.

    Returns
    -------
    dict
    """
    m = {k: v for k, v in rec["metrics"].items() if k != "seeds" or seeds}
    return {"trial": rec["trial"], "params": dict(rec["params"]), "metrics": m}


def bound_share(points: list[dict], name: str) -> dict[str, float]:
    """The share of a front's points within 1 % (log: of a decade) of a box's non-physical end.

    Parameters
    ----------
    points : list of dict
        The front's records.
    name : str
        The controller.

    Returns
    -------
    dict
        ``"param@lo"`` / ``"param@hi"`` -> share, for the shares > 0.
    """
    out: dict[str, float] = {}
    if not points:
        return out
    for k, b in sp.space(name).items():
        if k.startswith("est_"):  # only the chosen estimator's parameter is read
            kind = {"est_cutoff": "difference", "est_lipschitz": "levant", "est_process": "kalman"}[
                k
            ]
            pts = [p for p in points if p["params"]["estimator"] == kind]
        else:
            pts = points
        if not pts:
            continue
        for end, val, phys in (("lo", b.lo, b.physical[0]), ("hi", b.hi, b.physical[1])):
            if phys:
                continue
            if b.log:
                near = [abs(math.log10(p["params"][k] / val)) < 0.01 for p in pts]
            else:
                near = [abs(p["params"][k] - val) < 0.01 * (b.hi - b.lo) for p in pts]
            share = sum(near) / len(pts)
            if share > 0:
                out[f"{k}@{end}"] = round(share, 3)
    return out


def summarize(
    studies: dict[str, list[dict]],
    st: DriveSettings,
    facts: dict,
    command: str = "fosmc drive tune",
) -> dict[str, Any]:
    """The search's data: per controller its front, convergence, choices and counts.

    Parameters
    ----------
    studies : dict
        Controller -> its records, in trial order.
    st : DriveSettings
        The settings they ran with.
    facts : dict
        :func:`~fosmc.experiments.drive.study.run_search`'s facts (bound, seconds).
    command : str
        The command that ran the search (for the provenance).

    Returns
    -------
    dict
        ``objectives``, ``reference``, ``rules``, ``bound``, ``controllers``
        (per controller ``n_trials``, ``n_feasible``, ``n_diverged``, ``start``,
        ``front``, ``front_half`` (its size), ``convergence``, ``chosen`` (rule ->
        record with its seeds, or None), ``estimators_on_front`` and
        ``bound_share``), and ``provenance``.
    """
    out: dict[str, Any] = {
        "objectives": list(OBJECTIVES),
        "reference": REFERENCE,
        "rules": {k: v[0] for k, v in RULES.items()},
        "bound": facts["bound"],
        "controllers": {},
    }
    for name, recs in studies.items():
        fr = front(recs)
        out["controllers"][name] = {
            "n_trials": len(recs),
            "n_feasible": sum(feasible(r) for r in recs),
            "n_diverged": sum(r["metrics"].get("status") == "diverged" for r in recs),
            "start": slim(recs[0], seeds=True),
            "front": [slim(r) for r in fr],
            "front_half": len(front(recs[: len(recs) // 2])),
            "convergence": convergence(recs),
            "chosen": {
                k: (
                    None
                    if (c := choose(fr, k)) is None
                    else slim(next(r for r in recs if r["trial"] == c["trial"]), seeds=True)
                )
                for k in RULES
            },
            "estimators_on_front": {
                e: sum(p["params"]["estimator"] == e for p in fr) for e in sp.ESTIMATORS
            },
            "bound_share": bound_share(fr, name),
        }
    out["provenance"] = {
        "command": command,
        "settings": dataclasses.asdict(st),
        "sampler": f"optuna NSGAIISampler(population_size={st.population}), seed = "
        "settings.seed + index of the controller in CONTROLLERS",
        "spaces": {n: {k: dataclasses.asdict(b) for k, b in sp.space(n).items()} for n in studies},
        "estimators": list(sp.ESTIMATORS),
        "bound_trial": facts.get("bound_trial"),
        "date": datetime.date.today().isoformat(),
        "fosmc": __version__,
        "seconds": facts.get("seconds"),
        "wall_seconds": facts.get("wall_seconds"),
    }
    return out


def _read_json(file: Any, source: str, what: str) -> Any:
    """The JSON of ``file`` (a path or a package resource); any failure names ``source``."""
    try:
        return json.loads(file.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{source}: cannot read {what} ({exc})") from None


def shipped_repeats() -> list[dict[str, Any]]:
    """The shipped repeats of the search with other seeds (``data/drive_fronts_seed<k>.json``).

    Returns
    -------
    list of dict
        Their data, by seed.
    """
    folder = resources.files("fosmc.experiments.drive").joinpath("data")
    names = sorted(p.name for p in folder.iterdir() if p.name.startswith("drive_fronts_seed"))
    return [load_fronts(name=n) for n in names]


def load_fronts(path: str | Path | None = None, *, name: str = "drive_fronts.json") -> dict[
        str, Any]:  # fmt: skip
    """The real-drive search's data: the shipped file, or ``path``.

    Parameters
    ----------
    path : path, optional
        A ``drive_fronts.json`` of ``fosmc drive tune``; default the shipped one.
    name : str
        The shipped file read when ``path`` is None.

    Returns
    -------
    dict
        The data, with its keys checked.

    Raises
    ------
    ValueError
        If the file cannot be read, is not JSON, or lacks a key (the message names it).
    """
    if path is None:
        source = f"fosmc/experiments/drive/data/{name}"
        file: Any = resources.files("fosmc.experiments.drive").joinpath(f"data/{name}")
    else:
        source, file = str(path), Path(path)
    data = _read_json(file, source, "the real-drive fronts")
    if not isinstance(data, dict):
        raise ValueError(f"{source}: the real-drive fronts must be a JSON object")
    for k in ("objectives", "controllers", "bound", "provenance", "reference"):
        if k not in data:
            raise ValueError(f"{source}: no {k!r} in the real-drive fronts")
    if data["objectives"] != list(OBJECTIVES):
        raise ValueError(
            f"{source}: objectives {data['objectives']!r}, expected {list(OBJECTIVES)!r}"
        )
    for name, c in data["controllers"].items():
        if name not in sp.CONTROLLERS:
            raise ValueError(f"{source}: unknown controller {name!r}")
        for k in ("front", "chosen", "convergence", "n_trials", "n_feasible"):
            if k not in c:
                raise ValueError(f"{source}: controllers.{name}: no {k!r}")
        for i, p in enumerate(c["front"]):
            if not feasible(p):
                raise ValueError(f"{source}: controllers.{name}.front[{i}] is not feasible")
    return data


def load_heldout(path: str | Path | None = None) -> dict[str, Any]:
    """The held-out validation's rows: the shipped ``heldout.json``, or ``path``.

    Parameters
    ----------
    path : path, optional
        A ``heldout.json`` of ``fosmc drive validate``; default the shipped one.

    Returns
    -------
    dict
        ``settings``, ``seeds`` and ``rows``.

    Raises
    ------
    ValueError
        If the file cannot be read, is not JSON, or lacks a key.
    """
    if path is None:
        source = "fosmc/experiments/drive/data/heldout.json"
        file: Any = resources.files("fosmc.experiments.drive").joinpath("data/heldout.json")
    else:
        source, file = str(path), Path(path)
    data = _read_json(file, source, "the held-out rows")
    if not isinstance(data, dict) or not all(k in data for k in ("settings", "seeds", "rows")):
        raise ValueError(f"{source}: the held-out rows need 'settings', 'seeds' and 'rows'")
    for i, r in enumerate(data["rows"]):
        if not isinstance(r, dict) or not {"config", "variant", "status"} <= set(r):
            raise ValueError(f"{source}: rows[{i}] needs 'config', 'variant' and 'status'")
    return data
