"""The figures of ``fosmc reproduce``: Figures 2-12 of the paper and the fixed-time check."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..._io import atomic_savefig

__all__ = ["FIGURES", "paper_figures"]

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


def paper_figures(runs, sweep, bounds, st, out: Path) -> dict[str, Path]:
    """Write Figures 2-12 and the fixed-time figure into ``out``; return name -> path.

    Parameters
    ----------
    runs : dict
        The runs of the figures, keyed "alpha=0.1", "alpha=0.5", "alpha=0.9",
        "case1/FoFxNTSM", "case1/ATDENTSM", "case2/AFoFxNTSM", "case2/ATDENTSM".
    sweep : list of dict
        Rows of the fixed-time check.
    bounds : SettlingBound
        The settling-time bounds.
    st : ReproduceSettings
        Format and sweep settings.
    out : Path
        Output folder.

    Returns
    -------
    dict
        Figure name (``fig02`` .. ``fig12``, ``fixed_time``) -> the file written.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ...plots import overlay

    paths = {}

    def save(fig, name):
        p = out / f"{name}.{st.fmt}"
        atomic_savefig(fig, p, dpi=110)
        plt.close(fig)
        paths[name] = p

    alpha = {k.replace("alpha=", "α = "): v for k, v in runs.items() if k.startswith("alpha=")}
    horizon = float(next(iter(runs.values())).time[-1])
    zoom = (min(1.0, horizon / 2), horizon)  # the steady part, on its own scale
    save(overlay(alpha, "error", "error (rad)", f"Figure 2. {FIGURES[2]}", symlog=1e-4,
                 zoom=zoom), "fig02")  # fmt: skip
    for case, fig0, ours in ((1, 3, "FoFxNTSM"), (2, 7, "AFoFxNTSM")):
        pair = {ours: runs[f"case{case}/{ours}"], "ATDENTSM": runs[f"case{case}/ATDENTSM"]}
        spec = [
            ("q", "q (rad)", {"reference": True}),
            ("error", "error (rad)", {"symlog": 1e-4, "zoom": zoom}),
            ("tau", "torque (N m)", {"clip_percentile": 99, "unit": "N m", "zoom": zoom}),
            ("s", "s (rad/s)", {"clip_percentile": 99, "unit": "rad/s"}),
        ]
        for k, (signal, label, kw) in enumerate(spec):
            n = fig0 + k
            save(overlay(pair, signal, label, f"Figure {n}. {FIGURES[n]}", **kw), f"fig{n:02d}")
    save(overlay({"AFoFxNTSM": runs["case2/AFoFxNTSM"]}, "adaptive", "l̂",
                 f"Figure 11. {FIGURES[11]}"), "fig11")  # fmt: skip
    save(overlay({"ATDENTSM": runs["case2/ATDENTSM"]}, "adaptive", "K̂ (rad/s²)",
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
