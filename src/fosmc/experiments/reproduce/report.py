"""The report of a reproduction: ``report.md``, ``report.html`` and ``report.json``.

:func:`write_report` lays out the verdicts, their robustness, the convergence
of the fair search, the tables of :mod:`fosmc.experiments.reproduce.tables`,
the figures and the fixed-time check, with the note on where the proof of
eqs. (16)-(18) fails. The Markdown and the HTML are rendered from the same
blocks (:mod:`fosmc.experiments.report`); ``report.json`` holds those blocks
and the unrounded numbers of the tables, so that a page built on the report
(``tools/make_findings.py``) reads data, never the Markdown.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from ... import control
from ..._io import atomic_write_text
from .. import report
from ..paper.verdicts import Verdict
from .figures import FIGURES
from .runs import Runs
from .settings import ReproduceSettings
from .tables import Tables

__all__ = ["write_report"]


def write_report(
    out: Path,
    st: ReproduceSettings,
    runs: Runs,
    verdicts: list[Verdict],
    tables: Tables,
    figs: dict[str, Path],
) -> None:
    """Write ``report.md``, ``report.html`` and ``report.json`` of a reproduction into ``out``.

    ``report.json`` holds ``title``, ``quick``, ``blocks`` (the report's blocks,
    each a list whose first item names its kind, as in
    :mod:`fosmc.experiments.report`) and ``tables`` (:attr:`Tables.data`, the
    unrounded numbers of the tables).

    Parameters
    ----------
    out : Path
        The (staging) output folder.
    st : ReproduceSettings
        The settings of the reproduction.
    runs : Runs
        What :func:`fosmc.experiments.reproduce.runs.run_all` simulated.
    verdicts : list of Verdict
        The verdicts of every claim.
    tables : Tables
        What :func:`fosmc.experiments.reproduce.tables.write_tables` wrote.
    figs : dict
        Figure name -> its file, of every figure written.
    """
    data, ideal, bounds = runs.data, runs.ideal, runs.bounds
    (rms_header, rms_rows, rms_caption, rd_header, rd_rows, closest_txt,
     met_header, met_rows, sw_header, sw_rows, numbers) = tables  # fmt: skip

    v_header = ["claim", "rule", "measured", "verdict", "robustness"]
    v_rows = [[v.claim, v.rule, v.measured, v.verdict, v.robustness_summary()] for v in verdicts]
    rob_header = ["claim", "setting", "verdict", "measured"]
    rob_rows = [
        [v.key, r["setting"], r["verdict"], r["measured"]] for v in verdicts for r in v.robustness
    ]
    conv_rows = [
        [
            f"Case {c}",
            name,
            f"{s['relative']:.3g}",
            f"{s['epsilon']:.3g}",
            "yes" if s["relative"] <= data[c]["provenance"]["settings"]["tolerance"] else "no",
        ]
        for c in data
        for name, s in data[c]["convergence"].items()
    ]
    quick_note = " (QUICK RUN: short horizon, coarse step; not the verdicts of the full run)"
    title = "fosmc reproduction of Ahmed, Azar & Tounsi (Entropy 2022), Sections 5-6" + (
        quick_note if st.is_quick else ""
    )
    prov = data[2]["provenance"]
    blocks: list[tuple] = [
        ("h1", title),
        (
            "p",
            "Every number below comes from fosmc.simulate. Comparative claims are judged at "
            "equal budgets on Pareto fronts from a fair search: every controller searched "
            f"with NSGA-II, {prov['budget_trials']['2N']} trials each, the same objectives "
            f"(steady RMS, steady peak torque, steady chattering over [{st.t_w:g}, T] s) "
            f"(`{prov['command']}`, seed {prov['settings']['seed']}, {prov['date']}). "
            f"Windows: start-up [0, {st.t_w:g}) s, steady [{st.t_w:g}, T] s.",
        ),
        ("h2", "The paper's claims"),
        ("table", v_header, v_rows),
        ("h2", "Robustness of each verdict"),
        (
            "p",
            "Each verdict recomputed with one choice changed: the budget (every budget of "
            "the fronts), the search budget (N instead of 2N trials), the control period, "
            "the fractional method, the first-sample treatment of ε(0) t^-α / Γ(1-α), the "
            "horizon, the initial state and the RMS window.",
        ),
        ("table", rob_header, rob_rows),
        ("h2", "Convergence of the fair search"),
        (
            "p",
            "Relative growth of the front's hypervolume (log10 objective space) from N to 2N "
            "trials, and the additive ε-indicator (decades) by which the 2N front improves "
            f"on the N front; converged if the growth is <= "
            f"{prov['settings']['tolerance']:.0%}.",
        ),
        (
            "table",
            ["case", "controller", "hypervolume growth", "ε (decades)", "converged"],
            conv_rows,
        ),
        ("h2", "RMS tracking error, ours beside the paper's"),
        ("p", rms_caption),
        ("table", rms_header, rms_rows),
        ("h2", "Readings of what the paper does not state"),
        (
            "p",
            "Fixed gains (AFoFxNTSM: the paper's; ATDENTSM: the fair choice), never tuned "
            "toward the paper. " + closest_txt,
        ),
        ("table", rd_header, rd_rows),
        ("h2", "All metrics (base setting)"),
        ("table", met_header, met_rows),
        ("h2", "Figures"),
    ]
    for case in (1, 2):
        blocks.append(
            (
                "fig",
                figs[f"pareto_case{case}"].name,
                f"Case {case}: the Pareto fronts (steady RMS against steady peak torque "
                "and against steady chattering)",
            )
        )
    for name, path in figs.items():
        if name.startswith("fig"):
            num = int(name[3:])
            blocks.append(("fig", path.name, f"Figure {num}. {FIGURES[num]}"))
    blocks += [
        ("h2", "Fixed-time check (not in the paper)"),
        (
            "p",
            "FoFxNTSM on the nominal plant from ε(0) = -m (1, 1, 1), for m over four decades; "
            f"step {st.sweep_dt:g} s for plant and controller, horizon {st.sweep_horizon:g} s. "
            "Beside it, the ideal sliding motion s ≡ 0 of eq. (12) solved by an independent "
            "full-memory method (fosmc.ideal_sliding, per joint, threshold "
            f"{st.sweep_threshold:g}/√3), with the paper's δ3 and with δ3 = 0. "
            f"Bounds: T1 = {bounds.T1:.4g} s (18), T2 = {bounds.T2:.4g} s (30), "
            f"Ts1 = {bounds.Ts1:.4g} s (31), Ts2 = {bounds.Ts2:.4g} s (46, as printed).",
        ),
        ("table", sw_header, sw_rows),
        ("p", _proof_note(ideal)),
        ("fig", figs["fixed_time"].name, "Settling times against the bounds"),
        ("h2", "Settings"),
        (
            "pre",
            json.dumps(
                {
                    "settings": dataclasses.asdict(st),
                    "AFoFxNTSM": control.AFoFxNTSM.paper().gains_dict(),
                    "FoFxNTSM": control.FoFxNTSM.paper().gains_dict(),
                    "plant": "AKB PUMA 560, 3-DOF, wrist locked (fosmc.robots.Puma560)",
                    "bounds": bounds._asdict(),
                },
                indent=2,
                default=str,
            ),
        ),
    ]
    atomic_write_text(out / "report.md", report.render_markdown(blocks))
    atomic_write_text(out / "report.html", report.render_html(blocks, title))
    doc = {"title": title, "quick": st.is_quick, "blocks": blocks, "tables": numbers}
    atomic_write_text(out / "report.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")


def _proof_note(ideal) -> str:
    """Where the proof of (16)-(18) fails, with the ideal motion's numbers at the largest ε(0)."""
    r = [x for x in ideal if math.isfinite(x.t_cross)]
    r = max(r, key=lambda x: x.magnitude) if r else None
    nums = (
        f" From ε(0) = {r.magnitude:g} rad the ideal motion crosses ε = 0 at {r.t_cross:.3g} s, "
        f"undershoots to {r.undershoot:.3g} ε(0), and V̇1 = ε ε̇ reaches +{r.vdot_max:.3g} rad²/s."
        if r
        else ""
    )
    return (
        "Why the error is not fixed-time: eqs. (14)-(15) hold, but the step to (16) drops "
        "-δ3 εᵀ D^(α-1) ε, which is not sign-definite. D^(α-1) ε = I^(1-α) ε is a weighted mean "
        "of the past error, so when ε reaches 0 the memory is not 0, ε̇ is not 0, and ε crosses: "
        "ε = 0 is not invariant for (12), and V1 = ½ εᵀε cannot be a Lyapunov function of a "
        "system with memory." + nums + " Afterwards δ1 |ε|^β1 ≈ δ3 |I^(1-α) ε| and the memory "
        "decays only like t^-α, so the settling time grows with ε(0). With δ3 = 0 the motion "
        "is memoryless and settles before T1 for every ε(0), as the table shows: the slow "
        "settling is a property of the paper's surface, not of the simulator (whose ε follows "
        "the ideal motion; tests/test_ideal_sliding.py)."
    )
