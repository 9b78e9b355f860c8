"""``realism.md``, ``realism.html`` and ``realism.json``, rendered from the same data.

Every output of a quick study says so: the title of the reports and of each
figure, ``"quick": true`` in the JSON and in ``MANIFEST.json``. The JSON holds,
besides the numbers, the report's blocks (``report``: what the Markdown and the
HTML are rendered from), so that a page built on the study
(``tools/make_findings.py``) reads data, never the Markdown.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from ... import __version__
from ..._io import atomic_write_text
from ..report import render_html, render_markdown
from . import conditions as cd
from . import figures as fg
from .sources import encoder_resolution, hardware_table
from .startup import BLEND_TIME
from .verdicts import FAILS, HOLDS, claim_verdicts

__all__ = ["clean", "write_report"]

COMBINED = ("ideal", "realistic", "realistic_blended")


def clean(o):
    """JSON-ready: non-finite floats become None, tuples lists, numpy scalars floats.

    Parameters
    ----------
    o : object
        Nested data.

    Returns
    -------
    object
        The same data, made of dicts, lists, strings, ints, floats and None.
    """
    if isinstance(o, dict):
        return {str(k): clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [clean(v) for v in o]
    if isinstance(o, bool) or o is None or isinstance(o, str | int):
        return o
    if isinstance(o, float | np.floating):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.ndarray):
        return clean(o.tolist())
    if isinstance(o, Path):
        return str(o)
    return str(o)


def _g(x: float | None, unit: str = "") -> str:
    return "—" if x is None else f"{x:.3g}{unit}"


def _spread(cell: dict, key: str) -> str:
    s = cell["metrics"][key]
    if s["median"] is None:
        return "—"
    if cell["n"] > 1 and s["min"] != s["max"]:
        return f"{s['median']:.3g} [{s['min']:.3g}–{s['max']:.3g}]"
    return f"{s['median']:.3g}"


def _div(cell: dict) -> str:
    if cell["status"] == "missing":
        return "not run"
    return f"{cell['n_diverged']}/{cell['n']}" if cell["n_diverged"] else f"no (0/{cell['n']})"


def cell_row(label: str, cell: dict) -> list[str]:
    """One row of the metrics table of a cell.

    Parameters
    ----------
    label : str
        The row's name.
    cell : dict
        A cell of :func:`.study.aggregate`.
    """
    return [label, _spread(cell, "rms_steady"), _spread(cell, "rms_startup_qd"),
            _spread(cell, "peak_tau_startup"), _spread(cell, "peak_tau_steady"),
            _spread(cell, "chattering_steady"), _spread(cell, "saturated_seconds"),
            _div(cell)]  # fmt: skip


HEAD = ["controller", "steady RMS, rad", "start-up RMS to q_d, rad", "start-up peak |τ|, N m",
        "steady peak |τ|, N m", "steady chattering, N m/s", "time in saturation, s",
        "diverged"]  # fmt: skip


def _traces(specs: list, key: str, entry: str):
    return next((s for s in specs if s.condition == key and s.entry == entry and s.trace),
                None)  # fmt: skip


def _figures(out: Path, cells: dict, conds: list, ents: list, specs: list, quick: bool,
             study: str) -> list:  # fmt: skip
    blocks = []
    fg.heatmap(out / fg.HEATMAP, cells, conds, ents, quick)
    blocks.append(("fig", fg.HEATMAP, "median steady RMS error per condition (rows) and "
                   "controller (columns), log colour scale; grey: every run diverged"))  # fmt: skip
    keys = {c.key for c in conds}
    picks = {}
    for ck, cl in (("torque_100", "limits 100 %"), ("torque_50", f"limits {cd.REDUCED:.0%}")):
        for ek, el in (("case2/AFoFxNTSM/paper", "AFoFxNTSM paper"),
                       ("case2/ATDENTSM/paper", "ATDENTSM paper")):  # fmt: skip
            if ck in keys:
                picks[(cl, el)] = _traces(specs, ck, ek)
    if picks:
        fg.torque_figure(out / fg.TORQUE_FIG, out / "traces", picks, quick, study=study)
        blocks.append(("fig", fg.TORQUE_FIG, "applied torque of joints 1-3 over the first "
                       "2 s under saturation (Case 2, paper gains)"))  # fmt: skip
    if "encoder" in keys:
        enc = {el: {"ideal": _traces(specs, "ideal", ek), "encoder": _traces(specs, "encoder", ek)}
               for ek, el in (("case2/AFoFxNTSM/paper", "AFoFxNTSM paper"),
                              ("case2/ATDENTSM/paper", "ATDENTSM paper"))}  # fmt: skip
        fg.encoder_figure(
            out / fg.ENCODER_FIG, out / "traces", enc, encoder_resolution(), quick, study=study
        )
        blocks.append(("fig", fg.ENCODER_FIG, "tracking error with an ideal sensor and with the "
                       "PUMA's quantized encoders (Case 2, paper gains)"))  # fmt: skip
    return blocks


def _tde_text(cells: dict, ents: list) -> str:
    parts = []
    for key in ("torque_100", "torque_50", "realistic"):
        if key not in cells:
            continue
        for e in ents:
            if e.name != "ATDENTSM" or e.case != 2:
                continue
            c = cells[key][e.key]
            if c["status"] == "missing":
                continue
            if c["n_diverged"]:
                parts.append(
                    f"{e.label} under {cd.condition(key).label}: diverged in "
                    f"{c['n_diverged']}/{c['n']} runs ({c['first_divergence']})"
                )
            else:
                parts.append(
                    f"{e.label} under {cd.condition(key).label}: steady RMS "
                    f"{_spread(c, 'rms_steady')} rad, "
                    f"{_spread(c, 'saturated_seconds')} s in saturation"
                )
    rule = "The simulator feeds the TDE the applied torque (after saturation and delay)."
    return (
        f"ATDENTSM estimates H from its own past torque (Ĥ = τ(t-L) - M̄ q̈(t-L)). {rule} "
        "With the commanded torque, a saturated command makes Ĥ exceed the true H by the "
        "torque the drive did not give, which the next command adds again: the TDE "
        "integrates the saturation excess (windup). Before the simulator applied this rule "
        "(fosmc at commit 074023f), ATDENTSM.paper() at 50 % of the limits diverged at "
        "t = 4.82 s (tracking error beyond q_bound), and ran at 75 % and 100 %. Measured now: "
        + "; ".join(parts)
        + "."
    )


def _conclusion(verdicts: list[dict], conds: list) -> str:
    keys = [c.key for c in conds]
    real = "realistic" if "realistic" in keys else keys[-1]
    hold = [v["claim"] for v in verdicts if v["per_condition"][real]["verdict"] == HOLDS]
    fail = [v["claim"] for v in verdicts if v["per_condition"][real]["verdict"] == FAILS]
    robust = [v["claim"] for v in verdicts
              if all(p["verdict"] == HOLDS for p in v["per_condition"].values())]  # fmt: skip
    return (
        f"Under '{cd.condition(real).label}' (with the claim's tuned gains) "
        f"{len(hold)} claim(s) hold: {'; '.join(hold) or 'none'}. "
        f"{len(fail)} fail: {'; '.join(fail) or 'none'}. Held under every condition: "
        f"{'; '.join(robust) or 'none'}. See the table of verdicts for the condition that "
        "breaks each one, and the cells for the numbers."
    )


def _platforms(names: list[str]) -> str:
    """The sentence on the platforms that computed the runs (``fosmc.sim.platform``)."""
    if not names:
        return ""
    if len(names) == 1:
        return f" Every run was computed on one platform ({names[0]})."
    return (
        f" The runs were computed on {len(names)} platforms ({', '.join(names)}): chattering "
        "loops round differently on each, so a rerun on one platform may move single "
        "numbers, and a verdict that rests on one of them."
    )


def write_report(out: Path, st, conds: list, ents: list, cells: dict, counts: dict,
                 specs: list, study: str = "") -> dict:  # fmt: skip
    """Write the figures, ``realism.md``, ``realism.html`` and ``realism.json`` into ``out``.

    Parameters
    ----------
    out : Path
        The staging folder (holds ``traces/``).
    st : RealismSettings
        The settings.
    conds, ents : list
        The conditions and controllers.
    cells : dict
        :func:`.study.aggregate`.
    counts : dict
        The run counts of :func:`.runner.run_specs`, and ``platforms``: the
        fingerprints of the platforms that computed the runs.
    specs : list of RunSpec
        The plan (to find the traced runs).
    study : str
        The study's fingerprint, which each trace must record.

    Returns
    -------
    dict
        ``verdicts`` (list of dict) and ``data`` (the JSON written: the
        settings, conditions, controllers, cells, verdicts and counts, and
        ``report``, the ``title`` and ``blocks`` the reports are rendered from).
    """
    verdicts = claim_verdicts(cells, conds, ents)
    q = " — QUICK study (short horizon, coarse step: not the real numbers)" if st.is_quick else ""
    skipped = counts.get("skipped", [])
    blocks: list[tuple] = [
        ("h1", "fosmc realism: do the paper's claims survive a real PUMA 560?" + q),
        ("p", ("" if st.engine == "simulate" else f"Engine {st.engine!r} (numbers to rounding "
               "of the single run's loop). ") +
              f"Horizon {st.horizon:g} s, plant step {st.dt:g} s, start-up window [0, "
              f"{st.t_w:g} s), {st.seeds} seed(s) per random condition; {counts['total']} runs "
              f"({counts['executed']} simulated now, {counts['done_before']} found done). "
              f"{len(skipped)} run(s) failed with an error (not a divergence)"
              + (" and are listed at the end; run the study again to retry them."
                 if skipped else ".") + _platforms(counts.get("platforms", []))),
        ("h2", "PUMA 560 hardware figures and their sources"),
        ("table", ["quantity", "joints 1-3", "unit", "source"],
         [[r["quantity"], ", ".join(f"{v:.4g}" for v in r["values"]), r["unit"], r["source"]]
          for r in hardware_table()]),
        ("h2", "Conditions"),
        ("table", ["key", "condition", "family", "settings", "Monte Carlo"],
         [[c.key, c.label, str(c.family), c.describe(), "yes" if c.random else "no"]
          for c in conds]),
    ]  # fmt: skip
    for key in COMBINED:
        if key in cells:
            blocks += [("h2", f"{cd.condition(key).label}: every controller"),
                       ("table", HEAD, [cell_row(f"C{e.case} {e.label}", cells[key][e.key])
                                        for e in ents])]  # fmt: skip
    blocks.append(("p", "Cells: median over the runs [min–max] where they differ; the "
                        "start-up RMS is taken against q_d (with a blended start, the "
                        "controller tracks a blended q_r over the first "
                        f"{BLEND_TIME:g} s)."))  # fmt: skip
    blocks += _figures(out, cells, conds, ents, specs, st.is_quick, study)
    blocks += [("h2", "Median steady RMS, rad (the heat map's numbers)"),
               ("table", ["condition"] + [f"C{e.case} {e.label}" for e in ents],
                [[c.label] + [("diverged" if cells[c.key][e.key]["status"] == "diverged"
                               else _g(cells[c.key][e.key]["metrics"]["rms_steady"]["median"]))
                              for e in ents] for c in conds])]  # fmt: skip
    blocks += [("h2", "The paper's claims under each condition (tuned gains; paper gains)"),
               ("table", ["claim"] + [c.key for c in conds],
                [[v["key"]] + [f"{p['verdict']}; {p['paper_verdict']}"
                               for p in v["per_condition"].values()]
                 for v in verdicts])]  # fmt: skip
    for v in verdicts:
        rows = [
            [c.label, p["verdict"], p["why"], p["paper_verdict"], p["paper_why"]]
            for c, p in zip(conds, v["per_condition"].values(), strict=True)
        ]
        blocks += [
            ("h2", f"{v['key']}: {v['claim']}"),
            ("p", "Rule: " + v["rule"]),
            ("table", ["condition", "tuned", "why", "paper gains", "why"], rows),
        ]
    blocks += [
        ("h2", "The TDE of ATDENTSM under saturation"),
        ("p", _tde_text(cells, ents)),
        ("h2", "What a practitioner should conclude"),
        ("p", _conclusion(verdicts, conds)),
    ]
    if skipped:
        blocks += [("h2", "Runs that failed with an error"),
                   ("table", ["run", "status", "message"],
                    [[str(i), status, msg[:300]] for i, status, msg in skipped])]  # fmt: skip
    title = "fosmc realism" + (" (quick)" if st.is_quick else "")
    atomic_write_text(out / "realism.md", render_markdown(blocks))
    atomic_write_text(out / "realism.html", render_html(blocks, title))
    data = clean({
        "fosmc": __version__, "quick": st.is_quick, "settings": dataclasses.asdict(st),
        "hardware": hardware_table(),
        "conditions": [dataclasses.asdict(c) | {"description": c.describe(), "random": c.random}
                       for c in conds],
        "entries": [dataclasses.asdict(e) for e in ents], "cells": cells, "verdicts": verdicts,
        "counts": counts, "report": {"title": title, "blocks": blocks},
    })  # fmt: skip
    atomic_write_text(out / "realism.json", json.dumps(data, indent=1) + "\n")
    return {"verdicts": verdicts, "data": data}
