"""The simulations of a reproduction: every run its verdicts, figures and tables need.

:func:`run_all` loads the fair-search data, runs the paper's gains and the
gains chosen for each claim in the base setting (keeping the runs the figures
show) and, in worker processes, under each toggle of
:func:`fosmc.experiments.paper.robustness.toggles`; it runs the fixed-time check and
its variants, the ideal sliding motion of eq. (12) and the readings of the
unstated settings, and returns them all as :class:`Runs`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ... import control, ideal_sliding, robots, scenarios, theory
from ...sim import Bounds, SimulationResult
from ...simulation import simulate
from ..paper import claims, fair, readings
from ..paper.robustness import Setting, run_summaries, toggles
from ..runs.executors import proc_start, worker_init
from .settings import ReproduceSettings

__all__ = ["Runs", "run_all"]


class Runs(NamedTuple):
    """Everything :func:`run_all` simulated, for the verdicts, figures and tables.

    Attributes
    ----------
    data : dict
        Case -> its fair-search data (:func:`fosmc.experiments.paper.fair.search.load_fair`).
    chosen : dict
        Claim key -> ``{"a": record, "b": record}``, the front points chosen for it.
    names : dict
        Claim key -> ``{"a": run name, "b": run name}``.
    alias : dict
        Run name -> the name of the unique run it shares.
    base_sums : dict
        Run name -> its summary metrics in the base setting.
    kept : dict
        Unique run name -> its :class:`fosmc.SimulationResult`, for the runs the figures show.
    rerun : dict
        Toggle :class:`fosmc.experiments.paper.robustness.Setting` -> run name -> summary metrics.
    sweeps : dict
        Label -> rows of the fixed-time check (the base step first).
    ideal : tuple of fosmc.ideal_sliding.FixedTimeRow
        The ideal sliding motion at the magnitudes of the check.
    bounds : NamedTuple
        :func:`fosmc.theory.settling_time_bound` of FoFxNTSM's paper gains.
    rd : list of dict
        The rows of :func:`fosmc.experiments.paper.readings.readings_table`.
    """

    data: dict[int, dict]
    chosen: dict
    names: dict
    alias: dict
    base_sums: dict
    kept: dict[str, SimulationResult]
    rerun: dict[Setting, dict]
    sweeps: dict[str, list[dict]]
    ideal: tuple
    bounds: tuple
    rd: list[dict]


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
        res = simulate(robot, ctrl, sc, dt=step, control_dt=step, bounds=Bounds(q=1e3, tau=1e12))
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

    ctx = mp.get_context("spawn")
    pool = ctx.Pool(min(workers, len(jobs)), initializer=worker_init,
                    initargs=(os.getpid(), proc_start(os.getpid())))  # fmt: skip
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


def run_all(st: ReproduceSettings, tick: Callable[[str], None]) -> Runs:
    """Every simulation of a reproduction, in the base setting and under each toggle.

    Parameters
    ----------
    st : ReproduceSettings
        The settings of the reproduction.
    tick : callable
        Called with a label before each simulation.

    Returns
    -------
    Runs
        The fair-search data, the chosen gains and every run's results.
    """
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
    return Runs(data, chosen, names, alias, base_sums, kept, rerun, sweeps, ideal, bounds, rd)
