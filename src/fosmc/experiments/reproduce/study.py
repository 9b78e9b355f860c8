"""Reproduce Sections 5 and 6 of the paper, and judge each of its claims fairly and robustly.

Everything is computed by :func:`fosmc.simulate`. The comparative claims are
judged at equal budgets on the Pareto fronts of the fair search
(:mod:`fosmc.experiments.paper.fair.search`, shipped as data; ``fosmc tune --fair``
regenerates it), each verdict is recomputed under the settings of
:func:`fosmc.experiments.paper.robustness.toggles`, and the readings of what the
paper leaves unstated are tabled against its RMS numbers. ``OUT`` receives
Figures 2-12, a Pareto figure per case, the fixed-time check,
``verdicts.json``, ``pareto.csv``, ``readings.csv``, the tables, and
``report.md`` / ``report.html`` rendered from the same data.

This module is the driver: :func:`reproduce` writes everything into a staging
folder and swaps it in once complete, running in order the simulations
(:mod:`fosmc.experiments.reproduce.runs`), the verdicts, the figures, the
tables (:mod:`fosmc.experiments.reproduce.tables`) and the report
(:mod:`fosmc.experiments.reproduce.report`); the settings are
:class:`~fosmc.experiments.reproduce.settings.ReproduceSettings`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ... import __version__, control, robots, scenarios
from ...sim.platform import compile_platform
from ...simulation import simulate
from ..paper import claims
from ..paper import one_controller_claims as claims_single
from ..paper.adaptation import adaptation_report
from ..paper.fair import space as fair_space
from ..paper.fair.figure import pareto_figure
from ..runs.ownership import check_own_folder, signature
from ..runs.publish import publish, restore_interrupted_swap
from .figures import paper_figures
from .report import write_report
from .runs import run_all
from .settings import ReproduceSettings
from .tables import write_tables

__all__ = ["reproduce"]


def reproduce(
    out: str | Path = "fosmc-reproduce",
    settings: ReproduceSettings | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run everything, write figures, tables, ``verdicts.json`` and the report into ``out``.

    Parameters
    ----------
    out : path
        Output folder: absent, empty, or a finished earlier reproduction (signed by
        its ``MANIFEST.json``, and holding only the files it lists), which is
        replaced whole; any other folder is refused
        (:func:`~fosmc.experiments.runs.ownership.check_own_folder`), so that no
        file that fosmc reproduce did not write is deleted. Everything is written into a
        staging folder beside it and renamed into place only once complete, so a
        killed run leaves the previous folder as it was; ``MANIFEST.json`` lists
        the files, the date and whether the run was quick.
    settings : ReproduceSettings, optional
        Default: the full run, ``ReproduceSettings()``.
    progress : callable, optional
        Called with a label before each simulation.

    Returns
    -------
    dict
        ``verdicts`` (a list of :class:`fosmc.experiments.paper.verdicts.Verdict`),
        ``rms`` rows, ``metrics`` (base-setting metrics of every run),
        ``readings``, ``sweep``, ``bounds``, and the written ``files``.
    """
    st = ReproduceSettings() if settings is None else settings
    out = Path(out)
    restore_interrupted_swap(out)  # a run killed while replacing it left it aside
    check_own_folder(out, "reproduce")
    manifest = {**signature("reproduce"), "fosmc": __version__, "quick": st.is_quick,
                "platform": compile_platform()}  # fmt: skip
    result = publish(out, lambda stage: _reproduce_into(stage, st, progress or (lambda _: None)),
                     manifest, check=lambda: check_own_folder(out, "reproduce"))  # fmt: skip
    result["files"] = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    return result


def _reproduce_into(out: Path, st: ReproduceSettings, tick: Callable[[str], None]) -> dict:
    """The whole job, written into the staging folder ``out``."""
    # 1.-3. every run (base setting and toggles), the fixed-time check, the ideal sliding
    # motion and the readings of the unstated settings
    runs = run_all(st, tick)
    data, chosen, names, alias, base_sums, kept, rerun, sweeps, ideal, bounds, rd = runs

    # 4. the verdicts
    verdicts = []
    for spec in claims.COMPARATIVE:
        v, _ = claims.comparative_verdict(spec, data[spec.case], rerun, names[spec.key])
        verdicts.append(v)
    res2 = kept[alias["case2/AFoFxNTSM"]]
    sc2 = scenarios.paper_case(2, st.horizon)
    adapt = adaptation_report(res2, robots.Puma560(), sc2, control.AFoFxNTSM.paper().omega)
    verdicts.append(claims_single.drift_verdict(base_sums, rerun, "case2/AFoFxNTSM", adapt))
    alpha_names = {0.1: "alpha=0.1", 0.5: "alpha=0.5", 0.9: "case2/AFoFxNTSM"}
    verdicts.append(claims_single.alpha_verdict(base_sums, rerun, alpha_names))
    verdicts.append(claims_single.reaching_verdict(sweeps, bounds))
    gap = claims_single.proof_gap(control.FoFxNTSM.paper())
    verdicts.append(claims_single.error_fixed_time_verdict(sweeps, list(ideal), bounds, gap))
    if st.is_quick:
        for v in verdicts:
            v.verdict = f"{v.verdict} (quick run)"
            for r in v.robustness:
                r["verdict"] = f"{r['verdict']} (quick run)"

    # 5. figures
    tick("figures and report")
    fig_runs = {
        "alpha=0.1": kept[alias["alpha=0.1"]],
        "alpha=0.5": kept[alias["alpha=0.5"]],
        "alpha=0.9": res2,
        "case1/FoFxNTSM": kept[alias["case1/FoFxNTSM"]],
        "case2/AFoFxNTSM": res2,
    }
    for case in (1, 2):
        key = alias.get(f"rms_case{case}/b")
        fig_runs[f"case{case}/ATDENTSM"] = (
            kept[key]
            if key in kept
            else simulate(
                robots.Puma560(),
                control.ATDENTSM.paper(),
                scenarios.paper_case(case, st.horizon),
                dt=st.dt,
                control_dt=st.control_dt,
            )
        )
    figs = paper_figures(fig_runs, sweeps[next(iter(sweeps))], bounds, st, out)
    for case in (1, 2):
        d = data[case]
        prop = fair_space.PROPOSED[case]
        marks = [(f"{name} paper/start gains", d["paper"][name], "*", name) for name in d["paper"]]
        spec = next(s for s in claims.COMPARATIVE if s.key == f"rms_case{case}")
        marks += [
            (f"{spec.a} chosen (RMS claim)", chosen[spec.key]["a"], "s", spec.a),
            (f"{spec.b} chosen (RMS claim)", chosen[spec.key]["b"], "D", spec.b),
        ]
        near = d.get("nearest_paper_rms", {}).get("ATDENTSM")
        if near:
            marks.append(("ATDENTSM nearest to the paper's RMS row", near[0], "v", "ATDENTSM"))
        figs[f"pareto_case{case}"] = pareto_figure(
            d,
            out / f"pareto_case{case}.{st.fmt}",
            marks,
            f"Case {case}: Pareto fronts of the fair search ({prop} and its baselines), "
            f"steady window [{st.t_w:g}, 20] s",
        )

    # 6. tables, machine-readable output and the report
    tables = write_tables(out, st, runs, verdicts)
    write_report(out, st, runs, verdicts, tables, figs)
    sw0 = sweeps[next(iter(sweeps))]
    files: list[str] = []  # filled in by reproduce() once the folder is in place
    return {
        "verdicts": verdicts,
        "rms": tables.rms_rows,
        "metrics": base_sums,
        "readings": rd,
        "sweep": sw0,
        "sweeps": sweeps,
        "ideal": ideal,
        "bounds": bounds._asdict(),
        "files": files,
        "chosen": chosen,
    }
