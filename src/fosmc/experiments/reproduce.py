"""Reproduce Sections 5 and 6 of the paper: figures 2-12, the RMS table, a fixed-time check.

Everything is computed by :func:`fosmc.simulate` with the settings recorded in
:class:`ReproduceSettings`; the report states them, and the verdict on each of
the paper's claims is derived from the numbers by the rule printed beside it.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import control, metrics, robots, scenarios, theory
from ..sim import SimulationResult, simulate
from ._io import atomic_savefig, atomic_write_text
from ._paper import PAPER_RMS

__all__ = ["PAPER_RMS", "ReproduceSettings", "reproduce"]

SETTLE = 1e-2  # rad, threshold of the settling time in the tables


@dataclasses.dataclass(frozen=True)
class ReproduceSettings:
    """Settings of a reproduction run.

    Parameters
    ----------
    horizon : float
        Simulated time of Figures 2-12, s (the paper does not state it; 20 s is
        two periods of q_d).
    dt, control_dt : float
        Plant step and control period, s.
    sweep_magnitudes : tuple of float
        Initial error magnitudes of the fixed-time check, rad.
    sweep_horizon, sweep_dt : float
        Horizon and step (plant and control) of the fixed-time check, s.
    sweep_threshold : float
        Settling threshold of the fixed-time check, for ‖s‖ and ‖ε‖.
    fmt : {"png", "svg", "pdf"}
        Figure format.
    """

    horizon: float = 20.0
    dt: float = 1e-4
    control_dt: float = 1e-3
    sweep_magnitudes: tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0, 10.0)
    sweep_horizon: float = 3.0
    sweep_dt: float = 1e-5
    sweep_threshold: float = 1e-3
    fmt: str = "png"

    @classmethod
    def quick(cls, fmt: str = "png") -> ReproduceSettings:
        """A short, coarse run for CI (same structure, fewer steps)."""
        return cls(horizon=4.0, dt=2e-4, control_dt=1e-3, sweep_horizon=1.5, sweep_dt=5e-5,
                   fmt=fmt)  # fmt: skip

    def __post_init__(self) -> None:
        if self.fmt not in ("png", "svg", "pdf"):
            raise ValueError(f"unknown format {self.fmt!r}; valid values are 'png', 'svg', 'pdf'")


# --- the runs ----------------------------------------------------------------------------
def _runs(st: ReproduceSettings, tick: Callable[[str], None]) -> dict[str, SimulationResult]:
    robot = robots.Puma560()
    out = {}

    def run(key, ctrl, case):
        tick(key)
        out[key] = simulate(robot, ctrl, scenarios.paper_case(case, st.horizon), dt=st.dt,
                            control_dt=st.control_dt)  # fmt: skip

    for a in (0.1, 0.5, 0.9):
        run(f"alpha={a}", control.AFoFxNTSM.paper().replace(alpha=a), 2)
    run("case1/FoFxNTSM", control.FoFxNTSM.paper(), 1)
    run("case1/ATDENTSM", control.ATDENTSM.paper(), 1)
    run("case2/AFoFxNTSM", control.AFoFxNTSM.paper(), 2)
    run("case2/ATDENTSM", control.ATDENTSM.paper(), 2)
    return out


def _sweep(st: ReproduceSettings, tick: Callable[[str], None]) -> list[dict]:
    """FoFxNTSM on the nominal plant from ε(0) = -m (1, 1, 1), for each magnitude m."""
    robot = robots.Puma560()
    base = scenarios.paper_case(1, st.sweep_horizon)
    qd0 = base.reference_at([0.0])[0][0]
    rows = []
    for m in st.sweep_magnitudes:
        tick(f"fixed-time m={m:g}")
        sc = base.replace(q0=qd0 - m, name=f"nominal, |e0| = {m:g} rad per joint")
        res = simulate(robot, control.FoFxNTSM.paper(), sc, dt=st.sweep_dt,
                       control_dt=st.sweep_dt, q_bound=1e3, tau_bound=1e12)  # fmt: skip
        ns = np.linalg.norm(res.s, axis=1)
        ne = np.linalg.norm(res.error, axis=1)
        rows.append({
            "m": m,
            "t_s": _settle(res.time, ns, st.sweep_threshold),
            "t_e": _settle(res.time, ne, st.sweep_threshold),
            "peak_tau": float(np.max(np.abs(res.tau))),
        })  # fmt: skip
    return rows


def _settle(t: np.ndarray, x: np.ndarray, thr: float) -> float:
    """First time after which x stays below thr (inf if it never does)."""
    above = np.nonzero(x >= thr)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] + 1 >= t.size:
        return math.inf
    return float(t[above[-1] + 1])


# --- figures -----------------------------------------------------------------------------
FIGURES = {
    2: "Tracking errors of AFoFxNTSM in Case 2 at α = 0.1, 0.5 and 0.9",
    3: "Case 1: position tracking, FoFxNTSM and ATDENTSM",
    4: "Case 1: tracking errors",
    5: "Case 1: control inputs",
    6: "Case 1: sliding surfaces (each method's own s)",
    7: "Case 2: position tracking, AFoFxNTSM and ATDENTSM",
    8: "Case 2: tracking errors",
    9: "Case 2: control inputs",
    10: "Case 2: sliding surfaces (each method's own s)",
    11: "Case 2: adaptive estimates l̂1..l̂3 of AFoFxNTSM, eq. (34)",
    12: "Case 2: adaptive switching gains K̂1..K̂3 of ATDENTSM",
}


def _figures(runs, sweep, bounds, st, out: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..plots import overlay

    paths = {}

    def save(fig, name):
        p = out / f"{name}.{st.fmt}"
        atomic_savefig(fig, p, dpi=110)
        plt.close(fig)
        paths[name] = p

    alpha = {k.replace("alpha=", "α = "): v for k, v in runs.items() if k.startswith("alpha=")}
    save(overlay(alpha, "error", "error (rad)", f"Figure 2. {FIGURES[2]}", symlog=1e-4), "fig02")
    for case, fig0, ours in ((1, 3, "FoFxNTSM"), (2, 7, "AFoFxNTSM")):
        pair = {ours: runs[f"case{case}/{ours}"], "ATDENTSM": runs[f"case{case}/ATDENTSM"]}
        spec = [
            ("q", "q (rad)", {"reference": True}),
            ("error", "error (rad)", {"symlog": 1e-4}),
            ("tau", "torque (N m)", {"clip_percentile": 99}),
            ("s", "s", {"clip_percentile": 99}),
        ]
        for k, (signal, label, kw) in enumerate(spec):
            n = fig0 + k
            save(overlay(pair, signal, label, f"Figure {n}. {FIGURES[n]}", **kw), f"fig{n:02d}")
    save(overlay({"AFoFxNTSM": runs["case2/AFoFxNTSM"]}, "gains", "l̂",
                 f"Figure 11. {FIGURES[11]}"), "fig11")  # fmt: skip
    save(overlay({"ATDENTSM": runs["case2/ATDENTSM"]}, "gains", "K̂ (rad/s²)",
                 f"Figure 12. {FIGURES[12]}"), "fig12")  # fmt: skip

    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    m = [r["m"] for r in sweep]
    ax.loglog(m, [r["t_s"] for r in sweep], "o-", label=f"‖s‖ < {st.sweep_threshold:g}")
    te = np.array([r["t_e"] for r in sweep])
    ok = np.isfinite(te)
    ax.loglog(np.array(m)[ok], te[ok], "s-", label=f"‖ε‖ < {st.sweep_threshold:g} rad")
    if not ok.all():
        ax.loglog(
            np.array(m)[~ok],
            np.full((~ok).sum(), st.sweep_horizon),
            "^",
            color="C1",
            ms=9,
            label=f"‖ε‖ not settled within the {st.sweep_horizon:g} s horizon",
        )
    ax.axhline(bounds.Ts1, color="k", ls="--", label=f"Ts1, eq. (31) = {bounds.Ts1:.3g} s")
    ax.axhline(bounds.T2, color="gray", ls=":", label=f"T2, eq. (30) = {bounds.T2:.3g} s")
    ax.axhline(bounds.Ts2, color="k", ls="-.", lw=0.8,
               label=f"Ts2, eq. (46) as printed = {bounds.Ts2:.3g} s (AFoFxNTSM)")  # fmt: skip
    ax.set_xlabel("initial error per joint |ε(0)| (rad)")
    ax.set_ylabel("settling time (s)")
    ax.set_title("Fixed-time check: FoFxNTSM, nominal plant")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save(fig, "fixed_time")
    return paths


# --- tables and verdicts -----------------------------------------------------------------
def _metric_row(name: str, res: SimulationResult) -> dict:
    return {
        "run": name,
        "rms": [float(v) for v in metrics.rms(res)],
        "settling": float(np.max(metrics.settling_time(res, SETTLE))),
        "peak_tau": float(np.max(metrics.peak_torque(res))),
        "chattering": float(np.mean(metrics.chattering(res))),
        "effort": metrics.control_effort(res),
    }


def _verdicts(rows: dict, runs, sweep, bounds) -> list[tuple[str, str, str, str]]:
    """(claim, rule, measured, verdict) for each of the paper's claims."""
    a, b = rows["case2/AFoFxNTSM"], rows["case2/ATDENTSM"]
    out = []
    ratio = b["chattering"] / a["chattering"]
    v = "reproduced" if ratio >= 10 else ("partly reproduced" if ratio > 1 else "not reproduced")
    out.append(("Chatter-free control inputs (smoother than ATDENTSM)",
                "chattering index of ATDENTSM / AFoFxNTSM: >= 10 reproduced, > 1 partly",
                f"{a['chattering']:.4g} against {b['chattering']:.4g} N m/s (ratio {ratio:.3g})",
                v))  # fmt: skip
    v = "reproduced" if a["settling"] < b["settling"] else "not reproduced"
    out.append(("Faster convergence than ATDENTSM",
                f"settling time to {SETTLE:g} rad (max over joints), AFoFxNTSM < ATDENTSM",
                f"{a['settling']:.3g} s against {b['settling']:.3g} s", v))  # fmt: skip
    lower = [x < y for x, y in zip(a["rms"], b["rms"], strict=True)]
    v = "reproduced" if all(lower) else ("partly reproduced" if any(lower) else "not reproduced")
    out.append(("Lower RMS tracking error than ATDENTSM",
                "RMS per joint, AFoFxNTSM < ATDENTSM on all joints (partly: on some)",
                "AFoFxNTSM " + ", ".join(f"{x:.4g}" for x in a["rms"]) + "; ATDENTSM "
                + ", ".join(f"{x:.4g}" for x in b["rms"]) + " rad", v))  # fmt: skip
    g = runs["case2/AFoFxNTSM"].gains
    half = g[g.shape[0] // 2]
    growth = float(np.max((g[-1] - half) / np.maximum(g[-1], 1e-300)))
    v = "reproduced" if growth <= 0.05 else "not reproduced"
    out.append(("No drift of the adaptive estimates",
                "growth of l̂ over the second half of the run <= 5 % of its final value",
                f"final l̂ = {', '.join(f'{x:.3g}' for x in g[-1])}; second-half growth "
                f"{100 * growth:.2g} %", v))  # fmt: skip
    alpha = {k: float(np.mean(metrics.rms(r))) for k, r in runs.items() if k.startswith("alpha")}
    best = min(alpha, key=alpha.get)
    others_track = all(
        np.max(np.abs(runs[k].error[runs[k].time > runs[k].time[-1] / 2])) < 1e-2
        for k in alpha if k != "alpha=0.9"
    )  # fmt: skip
    if best == "alpha=0.9" and not others_track:
        v = "reproduced"
    elif best == "alpha=0.9":
        v = "partly reproduced"
    else:
        v = "not reproduced"
    out.append(("α = 0.9 tracks best; α = 0.1 and 0.5 do not reach the trajectory",
                "α = 0.9 has the lowest mean RMS (partly, if 0.1 and 0.5 still reach it: "
                "max |ε| < 1e-2 rad over the second half)",
                "; ".join(f"{k.replace('alpha=', 'α = ')}: {x:.4g}" for k, x in alpha.items())
                + f" rad; α = 0.1 and 0.5 reach it: {others_track}", v))  # fmt: skip
    ts = [r["t_s"] for r in sweep]
    te = [r["t_e"] for r in sweep]
    m = [r["m"] for r in sweep]
    v = "reproduced" if max(ts) <= bounds.Ts1 else "not reproduced"
    out.append(("Fixed-time reaching (Theorem 1): ‖s‖ reaches 0 before the bound whatever ε(0)",
                f"reaching time of ‖s‖ < threshold <= Ts1 for |ε(0)| from {min(m):g} to "
                f"{max(m):g} rad",
                f"{min(ts):.3g}-{max(ts):.3g} s; T2 = {bounds.T2:.3g} s, "
                f"Ts1 = {bounds.Ts1:.3g} s", v))  # fmt: skip
    finite = [x for x in te if math.isfinite(x)]
    bounded = len(finite) == len(te) and max(te) <= bounds.Ts1
    v = "reproduced" if bounded else "not reproduced"
    spread = (f"{min(finite):.3g}-{max(finite):.3g} s" if finite else "never") + (
        ""
        if len(finite) == len(te)
        else f"; not within the horizon for {len(te) - len(finite)} of the magnitudes"
    )
    out.append(("Fixed-time convergence of the tracking error: ε settles before Ts1 whatever ε(0)",
                f"settling time of ‖ε‖ < threshold <= Ts1 = {bounds.Ts1:.3g} s for every |ε(0)|",
                spread, v))  # fmt: skip
    return out


# --- report ------------------------------------------------------------------------------
def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                   for r in rows)  # fmt: skip
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>\n"


def reproduce(
    out: str | Path = "fosmc-reproduce",
    settings: ReproduceSettings | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run everything, write figures, tables and ``report.md``/``report.html`` into ``out``.

    Parameters
    ----------
    out : path
        Output folder; created if needed. Every file is written atomically.
    settings : ReproduceSettings, optional
        Default: the full run, ``ReproduceSettings()``.
    progress : callable, optional
        Called with a label before each simulation.

    Returns
    -------
    dict
        The numbers of the report: ``rms`` rows, ``metrics``, ``sweep``,
        ``bounds``, ``verdicts``, and the written ``files``.
    """
    st = ReproduceSettings() if settings is None else settings
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tick = progress or (lambda _label: None)
    runs = _runs(st, tick)
    sweep = _sweep(st, tick)
    bounds = theory.settling_time_bound(control.FoFxNTSM.paper())
    tick("figures and report")
    figs = _figures(runs, sweep, bounds, st, out)
    rows = {k: _metric_row(k, r) for k, r in runs.items()}
    verdicts = _verdicts(rows, runs, sweep, bounds)

    # RMS table, ours beside the paper's
    rms_header = ["run", "ours q1", "ours q2", "ours q3", "paper q1", "paper q2", "paper q3"]
    rms_rows = []
    csv = ["run,ours_q1,ours_q2,ours_q3,paper_q1,paper_q2,paper_q3"]
    for key in ("case2/AFoFxNTSM", "case2/ATDENTSM", "case1/FoFxNTSM", "case1/ATDENTSM"):
        paper = PAPER_RMS.get(key.split("/")[1]) if key.startswith("case2") else None
        ours = rows[key]["rms"]
        rms_rows.append([key.replace("/", ", ").replace("case", "Case ")]
                        + [f"{v:.4g}" for v in ours]
                        + ([f"{v:.4g}" for v in paper] if paper else ["-", "-", "-"]))  # fmt: skip
        csv.append(",".join([key, *(repr(v) for v in ours),
                             *((repr(v) for v in paper) if paper else ("", "", ""))]))  # fmt: skip
    atomic_write_text(out / "rms_table.csv", "\n".join(csv) + "\n")
    window = f"whole run, [0, {st.horizon:g}] s"
    rms_caption = (
        f"RMS tracking error (rad), RMS_i = sqrt(mean(ε_i²)); horizon {st.horizon:g} s, "
        f"window {window}, dt {st.dt:g} s, control_dt {st.control_dt:g} s."
    )
    rms_md = rms_caption + "\n\n" + _md_table(rms_header, rms_rows)
    atomic_write_text(out / "rms_table.md", rms_md)

    met_header = ["run", "RMS q1", "RMS q2", "RMS q3", f"settling to {SETTLE:g} rad (s)",
                  "peak abs(τ) (N m)", "chattering (N m/s)", "effort (N² m² s)"]  # fmt: skip
    met_rows = [[k, *(f"{v:.4g}" for v in r["rms"]), f"{r['settling']:.3g}",
                 f"{r['peak_tau']:.4g}", f"{r['chattering']:.4g}", f"{r['effort']:.4g}"]
                for k, r in rows.items()]  # fmt: skip
    atomic_write_text(out / "metrics_table.md", _md_table(met_header, met_rows))
    sw_header = ["initial error per joint (rad)", f"‖s‖ < {st.sweep_threshold:g} at (s)",
                 f"‖ε‖ < {st.sweep_threshold:g} at (s)", "peak abs(τ) (N m)"]  # fmt: skip

    def when(x: float) -> str:
        return f"{x:.4g}" if math.isfinite(x) else f"not within {st.sweep_horizon:g} s"

    sw_rows = [[f"{r['m']:g}", when(r["t_s"]), when(r["t_e"]), f"{r['peak_tau']:.4g}"]
               for r in sweep]  # fmt: skip
    atomic_write_text(out / "fixed_time_table.md", _md_table(sw_header, sw_rows))
    v_header = ["claim", "rule", "measured", "verdict"]
    v_rows = [list(v) for v in verdicts]

    settings_txt = {
        "settings": dataclasses.asdict(st),
        "AFoFxNTSM": control.AFoFxNTSM.paper().gains_dict(),
        "FoFxNTSM": control.FoFxNTSM.paper().gains_dict(),
        "ATDENTSM": control.ATDENTSM.paper().gains_dict(),
        "plant": "AKB PUMA 560, 3-DOF, wrist locked (fosmc.robots.Puma560)",
        "bounds": bounds._asdict(),
    }
    # The report, in Markdown and HTML, from the same blocks.
    blocks: list[tuple] = [
        ("h1", "fosmc reproduction of Ahmed, Azar & Tounsi (Entropy 2022), Sections 5-6"),
        ("p", "Every number below comes from fosmc.simulate with the settings listed at the end."
              " The paper does not state its horizon, step or RMS window; ours are "
              f"{st.horizon:g} s, dt {st.dt:g} s, control_dt {st.control_dt:g} s, whole-run RMS."),
        ("h2", "The paper's claims"),
        ("table", v_header, v_rows),
        ("h2", "RMS tracking error, ours beside the paper's"),
        ("p", rms_caption),
        ("table", rms_header, rms_rows),
        ("h2", "All metrics"),
        ("table", met_header, met_rows),
        ("h2", "Figures"),
    ]  # fmt: skip
    for name, path in figs.items():
        if name == "fixed_time":
            continue
        num = int(name[3:])
        blocks.append(("fig", path.name, f"Figure {num}. {FIGURES[num]}"))
    blocks += [
        ("h2", "Fixed-time check (not in the paper)"),
        ("p", "FoFxNTSM on the nominal plant from ε(0) = -m (1, 1, 1), for m over four decades; "
              f"step {st.sweep_dt:g} s for plant and controller, horizon {st.sweep_horizon:g} s. "
              f"Bounds: T1 = {bounds.T1:.4g} s (18), T2 = {bounds.T2:.4g} s (30), "
              f"Ts1 = {bounds.Ts1:.4g} s (31), T3 = {bounds.T3:.4g} s (45, Ξ/V3 = 0), "
              f"Ts2 = {bounds.Ts2:.4g} s (46, as printed)."),
        ("table", sw_header, sw_rows),
        ("fig", figs["fixed_time"].name, "Settling times against the bounds"),
        ("h2", "Settings"),
        ("pre", json.dumps(settings_txt, indent=2, default=str)),
    ]  # fmt: skip
    md, ht = [], ["<!doctype html><html><head><meta charset='utf-8'><title>fosmc reproduction"
                  "</title><style>body{font-family:sans-serif;max-width:60em;margin:auto}"
                  "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
                  "img{max-width:100%}</style></head><body>"]  # fmt: skip
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2"):
            md.append(("# " if kind == "h1" else "## ") + b[1] + "\n")
            ht.append(f"<{kind}>{html.escape(b[1])}</{kind}>")
        elif kind == "p":
            md.append(b[1] + "\n")
            ht.append(f"<p>{html.escape(b[1])}</p>")
        elif kind == "table":
            md.append(_md_table(b[1], b[2]))
            ht.append(_html_table(b[1], b[2]))
        elif kind == "fig":
            md.append(f"![{b[2]}]({b[1]})\n\n*{b[2]}*\n")
            ht.append(f"<figure><img src='{html.escape(b[1])}' alt='{html.escape(b[2])}'>"
                      f"<figcaption>{html.escape(b[2])}</figcaption></figure>")  # fmt: skip
        elif kind == "pre":
            md.append("```json\n" + b[1] + "\n```\n")
            ht.append(f"<pre>{html.escape(b[1])}</pre>")
    ht.append("</body></html>")
    atomic_write_text(out / "report.md", "\n".join(md))
    atomic_write_text(out / "report.html", "\n".join(ht))
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    return {"rms": rms_rows, "metrics": rows, "sweep": sweep, "bounds": bounds._asdict(),
            "verdicts": verdicts, "files": files}  # fmt: skip
