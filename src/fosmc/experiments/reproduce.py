"""Reproduce Sections 5 and 6 of the paper, and judge each of its claims fairly and robustly.

Everything is computed by :func:`fosmc.simulate`. The comparative claims are
judged at equal budgets on the Pareto fronts of the fair search
(:mod:`fosmc.experiments.fair`, shipped as data; ``fosmc tune --fair``
regenerates it), each verdict is recomputed under the settings of
:func:`fosmc.experiments.robustness.toggles`, and the readings of what the
paper leaves unstated are tabled against its RMS numbers. ``OUT`` receives
Figures 2-12, a Pareto figure per case, the fixed-time check,
``verdicts.json``, ``pareto.csv``, ``readings.csv``, the tables, and
``report.md`` / ``report.html`` rendered from the same data.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import __version__, control, ideal_sliding, metrics, robots, scenarios, theory
from ..sim import simulate
from . import claims, claims_single, fair, readings, report
from ._io import atomic_write_text
from ._paper import PAPER_RMS
from .adaptation import adaptation_report
from .figures import FIGURES, paper_figures
from .pareto_figure import pareto_figure
from .robustness import Setting, run_summaries, toggles

__all__ = ["FIGURES", "PAPER_RMS", "ReproduceSettings", "reproduce"]


@dataclasses.dataclass(frozen=True)
class ReproduceSettings:
    """Settings of a reproduction run.

    Parameters
    ----------
    horizon : float
        Simulated time of Figures 2-12, s (the paper does not state it; 20 s is
        two periods of q_d, and the fronts were searched at 20 s).
    dt, control_dt : float
        Plant step and control period, s.
    t_w : float
        End of the start-up window, s: metrics are reported over [0, t_w),
        [t_w, T] and [0, T].
    sweep_magnitudes : tuple of float
        Initial error magnitudes of the fixed-time check, rad.
    sweep_horizon, sweep_dt : float
        Horizon and step (plant and control) of the fixed-time check, s.
    sweep_threshold : float
        Settling threshold of the fixed-time check, for ‖s‖ and ‖ε‖.
    fmt : {"png", "svg", "pdf"}
        Figure format.
    is_quick : bool
        A short, coarse run for CI: the report says so in its title and verdicts.
    fair_dir : str, optional
        A folder with ``fair_case1.json`` and ``fair_case2.json`` from
        ``fosmc tune --fair``; default the shipped data.
    workers : int
        Processes for the robustness runs, besides this one, which runs the rest
        (default: the cores but one, at least 1; 0 or 1 is not the same: 1 starts
        one worker). Results do not depend on it.
    """

    horizon: float = 20.0
    dt: float = 1e-4
    control_dt: float = 1e-3
    t_w: float = metrics.T_W
    sweep_magnitudes: tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0, 10.0)
    sweep_horizon: float = 3.0
    sweep_dt: float = 1e-5
    sweep_threshold: float = 1e-3
    fmt: str = "png"
    is_quick: bool = False
    fair_dir: str | None = None
    workers: int = dataclasses.field(default_factory=lambda: max(1, (os.cpu_count() or 2) - 1))

    @classmethod
    def quick(cls, fmt: str = "png") -> ReproduceSettings:
        """A short, coarse run for CI (same structure, fewer steps)."""
        return cls(
            horizon=4.0,
            dt=2e-4,
            control_dt=1e-3,
            sweep_horizon=1.5,
            sweep_dt=5e-5,
            fmt=fmt,
            is_quick=True,
        )

    def __post_init__(self) -> None:
        if self.fmt not in ("png", "svg", "pdf"):
            raise ValueError(f"unknown format {self.fmt!r}; valid values are 'png', 'svg', 'pdf'")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 0:
            raise ValueError(f"workers must be an integer >= 0, got {self.workers!r}")
        if not 0 < self.t_w < self.horizon:
            raise ValueError(f"t_w must lie in (0, horizon = {self.horizon:g}), got {self.t_w!r}")

    def base(self) -> Setting:
        """The base setting of the verdicts."""
        return Setting(
            f"base: control_dt {self.control_dt:g} s, SOE, first sample at t = h, "
            f"{self.horizon:g} s, literal q(0)",
            control_dt=self.control_dt,
            horizon=self.horizon,
        )


# --- the runs ------------------------------------------------------------------------------
def _sweep(st: ReproduceSettings, tick, ctrl: control.FoFxNTSM, step: float) -> list[dict]:
    """FoFxNTSM on the nominal plant from ε(0) = -m (1, 1, 1), for each magnitude m."""
    robot = robots.Puma560()
    base = scenarios.paper_case(1, st.sweep_horizon)
    qd0 = base.reference_at([0.0])[0][0]
    rows = []
    for m in st.sweep_magnitudes:
        tick(f"fixed-time m={m:g}")
        sc = base.replace(q0=qd0 - m, name=f"nominal, |e0| = {m:g} rad per joint")
        res = simulate(robot, ctrl, sc, dt=step, control_dt=step, q_bound=1e3, tau_bound=1e12)
        ns = np.linalg.norm(res.s, axis=1)
        ne = np.linalg.norm(res.error, axis=1)
        rows.append(
            {
                "m": m,
                "t_s": _settle(res.time, ns, st.sweep_threshold),
                "t_e": _settle(res.time, ne, st.sweep_threshold),
                "peak_tau": float(np.max(np.abs(res.tau))),
            }
        )
    return rows


def _settle(t: np.ndarray, x: np.ndarray, thr: float) -> float:
    """First time after which x stays below thr (inf if it never does)."""
    above = np.nonzero(x >= thr)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] + 1 >= t.size:
        return math.inf
    return float(t[above[-1] + 1])


def _run_set(data: dict[int, dict]) -> tuple[dict, dict, dict]:
    """The runs every setting needs: paper gains, α, and the chosen pair of each claim."""
    runs = {
        "case2/AFoFxNTSM": (2, control.AFoFxNTSM.paper()),
        "alpha=0.1": (2, control.AFoFxNTSM.paper().replace(alpha=0.1)),
        "alpha=0.5": (2, control.AFoFxNTSM.paper().replace(alpha=0.5)),
        "case1/FoFxNTSM": (1, control.FoFxNTSM.paper()),
    }
    chosen, names = {}, {}
    for spec in claims.COMPARATIVE:
        budget = {k: claims._value(data[spec.case]["paper"][spec.a], k) for k in spec.constrained}
        picks = {
            side: claims.choose(data[spec.case]["fronts"][name], spec, budget)
            for side, name in (("a", spec.a), ("b", spec.b))
        }
        chosen[spec.key] = picks
        ctrls = claims.chosen_controllers(spec, picks)
        names[spec.key] = {}
        for side in ("a", "b"):
            key = f"{spec.key}/{side}"
            if ctrls[side] is not None:
                runs[key] = (spec.case, ctrls[side])
            names[spec.key][side] = key
    return runs, chosen, names


def _dedupe(runs: dict) -> tuple[dict, dict]:
    """Unique (case, controller) runs, and the map from each name to its unique run."""
    unique, alias = {}, {}
    for name, (case, ctrl) in runs.items():
        for uname, (ucase, uctrl) in unique.items():
            if ucase == case and uctrl == ctrl:
                alias[name] = uname
                break
        else:
            unique[name] = (case, ctrl)
            alias[name] = name
    return unique, alias


def _expand(sums: dict, alias: dict) -> dict:
    return {name: sums[u] for name, u in alias.items() if u in sums}


def _toggle_job(job: tuple) -> dict:
    unique, setting, dt, t_w = job
    return run_summaries(unique, setting, dt=dt, t_w=t_w)[0]


def _start_pool(workers: int, jobs: list[tuple]):
    """Submit the toggle jobs to ``workers`` processes (None, [] if ``workers`` is 0)."""
    if workers < 1 or not jobs:
        return None, []
    import multiprocessing as mp

    from .fair import _worker_init

    ctx = mp.get_context("spawn")
    pool = ctx.Pool(min(workers, len(jobs)), initializer=_worker_init, initargs=(os.getpid(),))
    return pool, [pool.apply_async(_toggle_job, (j,)) for j in jobs]


def _finish_pool(pool, pending: list, jobs: list[tuple], tick) -> list[tuple]:
    """(setting, summaries) of every job: from the pool, or run here if there is none."""
    if pool is None:
        out = []
        for unique, setting, dt, t_w in jobs:
            out.append((setting, run_summaries(unique, setting, dt=dt, t_w=t_w, progress=tick)[0]))
        return out
    try:
        res = []
        for job, fut in zip(jobs, pending, strict=True):
            res.append((job[1], fut.get()))
            tick(f"robustness: {job[1].label}")
        pool.close()
        return res
    finally:
        pool.terminate()  # at once, also on Ctrl-C: the workers' jobs are not resumable
        pool.join()


# --- the report ----------------------------------------------------------------------------
def _fmt_list(xs) -> str:
    return ", ".join(f"{x:.4g}" for x in xs)


def _pareto_rows(data: dict[int, dict], chosen: dict) -> list[dict]:
    rows = []
    for case, d in data.items():
        for name, recs in d["fronts"].items():
            rows += [
                {"case": case, "controller": name, "source": "front", **_flat(r)} for r in recs
            ]
        for name, rec in d["paper"].items():
            rows.append({"case": case, "controller": name, "source": "start (paper)", **_flat(rec)})
        for name, recs in d.get("nearest_paper_rms", {}).items():
            rows += [
                {
                    "case": case,
                    "controller": name,
                    "source": "nearest to the paper's RMS",
                    **_flat(r),
                }
                for r in recs[:1]
            ]
    for spec in claims.COMPARATIVE:
        for side, name in (("a", spec.a), ("b", spec.b)):
            rec = chosen[spec.key][side]
            if rec is not None:
                rows.append(
                    {
                        "case": spec.case,
                        "controller": name,
                        "source": f"chosen for {spec.key}",
                        **_flat(rec),
                    }
                )
    return rows


def _flat(rec: dict) -> dict:
    m = {k: v for k, v in rec["metrics"].items() if not isinstance(v, list | dict)}
    return {"trial": rec["trial"], "gains": json.dumps(rec["params"], sort_keys=True), **m}


def _csv(rows: list[dict]) -> str:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]

    def cell(v):
        s = repr(v) if isinstance(v, float) else str(v)
        return '"' + s.replace('"', '""') + '"' if ("," in s or '"' in s) else s

    lines = [",".join(keys)] + [",".join(cell(r.get(k, "")) for k in keys) for r in rows]
    return "\n".join(lines) + "\n"


def _readings_csv(rows: list[dict]) -> str:
    flat = []
    for r in rows:
        f = {k: r[k] for k in ("controller", "initial", "horizon", "control_dt", "window")}
        f |= {f"rms{j + 1}": r["rms"][j] for j in range(3)}
        f |= {f"paper{j + 1}": (r["paper"][j] if r["paper"] else "") for j in range(3)}
        f |= {"distance": r["distance"], "status": r["status"]}
        flat.append(f)
    return _csv(flat)


def reproduce(
    out: str | Path = "fosmc-reproduce",
    settings: ReproduceSettings | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run everything, write figures, tables, ``verdicts.json`` and the report into ``out``.

    Parameters
    ----------
    out : path
        Output folder: absent, empty, or a finished earlier reproduction (one with
        ``MANIFEST.json``), which is replaced whole. Everything is written into a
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
        ``verdicts`` (a list of :class:`fosmc.experiments.verdicts.Verdict`),
        ``rms`` rows, ``metrics`` (base-setting metrics of every run),
        ``readings``, ``sweep``, ``bounds``, and the written ``files``.
    """
    st = ReproduceSettings() if settings is None else settings
    out = Path(out)
    _check_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.staging-"))
    try:
        result = _reproduce_into(stage, st, progress or (lambda _label: None))
        manifest = {"fosmc": __version__, "quick": st.is_quick,
                    "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                    "files": sorted(p.name for p in stage.iterdir())}  # fmt: skip
        atomic_write_text(stage / MANIFEST, json.dumps(manifest, indent=1) + "\n")
        _swap_in(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    result["files"] = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    return result


MANIFEST = "MANIFEST.json"


def _check_out(out: Path) -> None:
    """``out`` must be absent, empty, or a finished reproduction (it is replaced whole)."""
    if out.is_symlink():
        raise OSError(f"output folder {str(out)!r} is a symbolic link; give a real folder")
    if not out.exists():
        return
    if not out.is_dir():
        raise OSError(f"output folder {str(out)!r} exists and is not a folder")
    names = [p.name for p in out.iterdir() if not p.name.startswith(".fosmc-write-test-")]
    if names and not (out / MANIFEST).is_file():
        raise OSError(
            f"output folder {str(out)!r} holds files but no {MANIFEST} of a finished "
            "reproduction; it would be replaced whole: choose an empty or new folder"
        )


def _swap_in(stage: Path, out: Path) -> None:
    """Replace ``out`` by the finished ``stage`` (two renames; the old one goes last)."""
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


def _reproduce_into(out: Path, st: ReproduceSettings, tick: Callable[[str], None]) -> dict:
    """The whole job, written into the staging folder ``out``."""
    fdir = None if st.fair_dir is None else Path(st.fair_dir)
    data = {
        c: fair.load_fair(c, None if fdir is None else fdir / f"fair_case{c}.json") for c in (1, 2)
    }

    # 1. every run, in the base setting (kept for the figures) and under each toggle
    runs, chosen, names = _run_set(data)
    unique, alias = _dedupe(runs)
    base = st.base()
    # the toggles run in worker processes while this one does the rest (see ``workers``)
    jobs = [(unique, setting, st.dt, st.t_w) for setting in toggles(base)]
    pool, pending = _start_pool(st.workers, jobs)
    try:
        fig_keys = [
            "case2/AFoFxNTSM",
            "alpha=0.1",
            "alpha=0.5",
            "case1/FoFxNTSM",
            "rms_case2/b",
            "rms_case1/b",
        ]
        base_u, kept = run_summaries(
            unique,
            base,
            dt=st.dt,
            t_w=st.t_w,
            progress=tick,
            keep=tuple(alias[k] for k in fig_keys if k in alias),
        )
        base_sums = _expand(base_u, alias)

        # 2. the fixed-time check, its variants, and the ideal sliding motion
        fofx = control.FoFxNTSM.paper()
        sweeps = {f"base: step {st.sweep_dt:g} s": _sweep(st, tick, fofx, st.sweep_dt)}
        sweeps["first sample: mean over [0, h]"] = _sweep(
            st, tick, fofx.replace(first_sample="mean"), st.sweep_dt
        )
        sweeps[f"step {2 * st.sweep_dt:g} s"] = _sweep(st, tick, fofx, 2 * st.sweep_dt)
        tick("ideal sliding motion")
        ideal = ideal_sliding.fixed_time_study(
            st.sweep_magnitudes,
            horizon=max(10.0, st.sweep_horizon),
            threshold=st.sweep_threshold / math.sqrt(3.0),
        )
        bounds = theory.settling_time_bound(fofx)

        # 3. the readings of the unstated settings
        atd = (unique.get(alias.get("rms_case2/b", ""), (2, control.ATDENTSM.paper())))[1]
        rd = readings.readings_table(
            {"AFoFxNTSM": control.AFoFxNTSM.paper(), "ATDENTSM": atd},
            dt=st.dt,
            horizons=(st.horizon / 2, st.horizon) if st.is_quick else readings.HORIZONS,
            control_dts=(st.control_dt,) if st.is_quick else readings.CONTROL_DTS,
            t_w=st.t_w,
            progress=tick,
        )

    except BaseException:
        if pool is not None:
            pool.terminate()
            pool.join()
        raise
    rerun = {}
    for setting, sums in _finish_pool(pool, pending, jobs, tick):
        rerun[setting] = _expand(sums, alias)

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
    verdicts.append(claims_single.error_fixed_time_verdict(sweeps, list(ideal), bounds))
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
        prop = fair.PROPOSED[case]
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

    # 6. tables and machine-readable output
    rms_header = [
        "run",
        "ours q1",
        "ours q2",
        "ours q3",
        "paper q1",
        "paper q2",
        "paper q3",
        "max factor from the paper",
        "peak abs(τ), start-up / steady (N m)",
    ]
    rms_rows, rms_csv = [], []

    def factor(ours, paper) -> str:
        return f"{math.exp(readings.distance(tuple(ours), paper)):.3g}x" if paper else "-"

    table_runs = [
        ("Case 2, AFoFxNTSM (paper gains)", "case2/AFoFxNTSM", "AFoFxNTSM"),
        ("Case 2, ATDENTSM (fair, RMS claim)", "rms_case2/b", "ATDENTSM"),
        ("Case 1, FoFxNTSM (paper gains)", "case1/FoFxNTSM", None),
        ("Case 1, ATDENTSM (fair, RMS claim)", "rms_case1/b", None),
    ]
    for label, key, paper_key in table_runs:
        m = base_sums.get(key)
        if not m or m.get("status") != "ok":
            continue
        ours = [m[f"rms{j}_whole"] for j in (1, 2, 3)]
        paper = PAPER_RMS.get(paper_key) if paper_key else None
        rms_rows.append(
            [
                label,
                *(f"{v:.4g}" for v in ours),
                *((f"{v:.4g}" for v in paper) if paper else ("-", "-", "-")),
                factor(ours, paper),
                f"{m['peak_tau_startup']:.4g} / {m['peak_tau_steady']:.4g}",
            ]
        )
        rms_csv.append(
            {
                "run": key,
                **{f"ours_q{j + 1}": v for j, v in enumerate(ours)},
                **{f"paper_q{j + 1}": (paper[j] if paper else "") for j in range(3)},
            }
        )
    near = data[2].get("nearest_paper_rms", {}).get("ATDENTSM")
    if near:
        m = near[0]["metrics"]
        rms_rows.append(
            [
                f"Case 2, ATDENTSM nearest to the paper's row (search trial "
                f"{near[0]['trial']}, at {data[2]['provenance']['settings']['horizon']:g} s)",
                *(f"{m[f'rms{j}_whole']:.4g}" for j in (1, 2, 3)),
                *(f"{v:.4g}" for v in PAPER_RMS["ATDENTSM"]),
                factor([m[f"rms{j}_whole"] for j in (1, 2, 3)], PAPER_RMS["ATDENTSM"]),
                f"{m['peak_tau_startup']:.4g} / {m['peak_tau_steady']:.4g}",
            ]
        )
    atomic_write_text(out / "rms_table.csv", _csv(rms_csv))
    rms_caption = (
        f"RMS tracking error (rad), RMS_i = sqrt(mean(ε_i²)) over the whole run "
        f"[0, {st.horizon:g}] s; dt {st.dt:g} s, control_dt {st.control_dt:g} s, "
        "literal q(0). Other readings below."
    )
    atomic_write_text(
        out / "rms_table.md", rms_caption + "\n\n" + report.md_table(rms_header, rms_rows)
    )

    rd_header = [
        "controller",
        "initial state",
        "horizon (s)",
        "control_dt (s)",
        "RMS window",
        "RMS q1",
        "RMS q2",
        "RMS q3",
        "max factor from the paper",
    ]
    rd_rows = [
        [
            r["controller"],
            readings.INITIAL[r["initial"]],
            f"{r['horizon']:g}",
            f"{r['control_dt']:g}",
            r["window"],
            *(f"{v:.4g}" for v in r["rms"]),
            f"{math.exp(r['distance']):.3g}x" if np.isfinite(r["distance"]) else "-",
        ]
        for r in rd
    ]
    atomic_write_text(out / "readings.csv", _readings_csv(rd))
    closest = {name: readings.closest(rd, name) for name in ("AFoFxNTSM", "ATDENTSM")}
    closest_txt = " ".join(
        f"{name}: closest reading {readings.INITIAL[c['initial']]}, {c['horizon']:g} s, "
        f"control_dt {c['control_dt']:g} s, RMS over the {c['window']} window: "
        f"{_fmt_list(c['rms'])} rad against {_fmt_list(c['paper'])}, within a factor "
        f"{math.exp(c['distance']):.3g} on every joint."
        for name, c in closest.items()
        if c
    )

    pareto_rows = _pareto_rows(data, chosen)
    atomic_write_text(out / "pareto.csv", _csv(pareto_rows))
    vjson = {
        "quick": st.is_quick,
        "settings": dataclasses.asdict(st),
        "verdicts": [v.to_json() for v in verdicts],
        "fair_search": {
            c: data[c]["provenance"] | {"convergence": data[c]["convergence"]} for c in data
        },
    }
    atomic_write_text(out / "verdicts.json", json.dumps(_clean(vjson), indent=1, allow_nan=False))

    met_header = [
        "run",
        "RMS start-up",
        "RMS steady",
        "RMS whole",
        "peak start-up (N m)",
        "peak steady (N m)",
        "chattering start-up",
        "chattering steady (N m/s)",
        "settling (s)",
    ]
    met_rows = [
        [
            k,
            *(f"{m[f'rms_{w}']:.4g}" for w in ("startup", "steady", "whole")),
            f"{m['peak_tau_startup']:.4g}",
            f"{m['peak_tau_steady']:.4g}",
            f"{m['chattering_startup']:.4g}",
            f"{m['chattering_steady']:.4g}",
            f"{m['settling']:.3g}",
        ]
        for k, m in base_sums.items()
        if m.get("status") == "ok"
    ]
    atomic_write_text(out / "metrics_table.md", report.md_table(met_header, met_rows))
    sw0 = sweeps[next(iter(sweeps))]
    sw_header = [
        "initial error per joint (rad)",
        f"‖s‖ < {st.sweep_threshold:g} at (s)",
        f"‖ε‖ < {st.sweep_threshold:g} at (s)",
        "ideal motion (12), ε settles at (s)",
        "ideal, δ3 = 0 (s)",
        "peak abs(τ) (N m)",
    ]

    def when(x: float, horizon: float) -> str:
        return f"{x:.4g}" if math.isfinite(x) else f"not within {horizon:g} s"

    sw_rows = [
        [
            f"{r['m']:g}",
            when(r["t_s"], st.sweep_horizon),
            when(r["t_e"], st.sweep_horizon),
            when(i.t_paper, 10.0),
            when(i.t_ablation, 10.0),
            f"{r['peak_tau']:.4g}",
        ]
        for r, i in zip(sw0, ideal, strict=True)
    ]
    atomic_write_text(out / "fixed_time_table.md", report.md_table(sw_header, sw_rows))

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
    files: list[str] = []  # filled in by reproduce() once the folder is in place
    return {
        "verdicts": verdicts,
        "rms": rms_rows,
        "metrics": base_sums,
        "readings": rd,
        "sweep": sw0,
        "sweeps": sweeps,
        "ideal": ideal,
        "bounds": bounds._asdict(),
        "files": files,
        "chosen": chosen,
    }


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


def _clean(o):
    """JSON-ready: non-finite floats become None, tuples lists, other objects strings."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, bool) or o is None or isinstance(o, str | int):
        return o
    if isinstance(o, float | np.floating):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    return str(o)
