"""The study's figures: the heat map, torque under saturation, tracking error with encoders.

Every figure is written atomically (:func:`fosmc._io.atomic_savefig`)
and says in its title when the study was quick.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..._io import atomic_savefig
from .traces import load_trace, trace_path

__all__ = ["ENCODER_FIG", "HEATMAP", "TORQUE_FIG", "encoder_figure", "heatmap", "torque_figure"]

HEATMAP = "realism_heatmap.png"
TORQUE_FIG = "realism_torque_saturation.png"
ENCODER_FIG = "realism_encoder_error.png"


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def heatmap(path: Path, cells: dict, conds: list, ents: list, quick: bool) -> Path:
    """Conditions × controllers coloured by the median steady RMS (log scale), divergences marked.

    A cell whose every run diverged is grey with "diverged"; one where some
    diverged shows the share that did.

    Parameters
    ----------
    path : Path
        The PNG to write.
    cells : dict
        :func:`.study.aggregate`.
    conds, ents : list
        Rows and columns.
    quick : bool
        Mark the figure as from a quick study.

    Returns
    -------
    Path
        ``path``, written.
    """
    plt = _plt()
    from matplotlib.colors import LogNorm

    z = np.full((len(conds), len(ents)), np.nan)
    for i, c in enumerate(conds):
        for j, e in enumerate(ents):
            v = cells[c.key][e.key]["metrics"]["rms_steady"]["median"]
            if v is not None and v > 0:
                z[i, j] = v
    finite = z[np.isfinite(z)]
    lo = float(finite.min()) if finite.size else 1e-6
    hi = float(finite.max()) if finite.size else 1.0
    fig, ax = plt.subplots(figsize=(1.1 * len(ents) + 4, 0.45 * len(conds) + 2.5))
    cmap = plt.get_cmap("viridis").with_extremes(bad="#bbbbbb")
    im = ax.imshow(np.ma.masked_invalid(z), cmap=cmap, aspect="auto",
                   norm=LogNorm(vmin=lo, vmax=max(hi, lo * 10)))  # fmt: skip
    for i, c in enumerate(conds):
        for j, e in enumerate(ents):
            cell = cells[c.key][e.key]
            if cell["status"] == "diverged":
                text = "diverged"
            elif cell["status"] == "missing":
                text = "not run"
            elif cell["n_diverged"]:
                text = f"{cell['n_diverged']}/{cell['n']} div."
            else:
                text = f"{z[i, j]:.1e}" if math.isfinite(z[i, j]) else ""
            ax.text(j, i, text, ha="center", va="center", fontsize=6,
                    color="black" if cell["status"] != "ok" else "white")  # fmt: skip
    ax.set_xticks(range(len(ents)), [f"C{e.case} {e.label}" for e in ents], rotation=60,
                  ha="right", fontsize=7)  # fmt: skip
    ax.set_yticks(range(len(conds)), [c.label for c in conds], fontsize=7)
    fig.colorbar(im, ax=ax, label="median steady RMS error, rad (log)")
    ax.set_title("fosmc realism: steady RMS per condition and controller"
                 + (" (QUICK study)" if quick else ""), fontsize=9)  # fmt: skip
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=120)
    plt.close(fig)
    return path


def _load(traces: Path, spec: Any, study: str) -> dict | None:
    """The checked trace of ``spec`` (None: no run, or no trace: it diverged or failed)."""
    if spec is None:
        return None
    return load_trace(trace_path(traces, spec), spec, study)


def torque_figure(path: Path, traces: Path, picks: dict, quick: bool, t_end: float = 2.0, *,
                  study: str = "") -> Path:  # fmt: skip
    """Applied torque of each joint under saturation, with the limits dashed.

    Parameters
    ----------
    path : Path
        The PNG to write.
    traces : Path
        The folder of the traced runs.
    picks : dict
        (condition label, controller label) -> its traced run (a RunSpec, or
        None), one column each.
    quick : bool
        Mark the figure as from a quick study.
    t_end : float
        Plot [0, t_end] s.
    study : str
        The study's fingerprint, which each trace must record.

    Returns
    -------
    Path
        ``path``, written.

    Raises
    ------
    TraceError
        If a trace is unreadable or not its run's (:func:`.traces.load_trace`).
    """
    plt = _plt()
    fig, axes = plt.subplots(3, max(1, len(picks)), figsize=(3.6 * max(1, len(picks)), 6.5),
                             squeeze=False, sharex=True)  # fmt: skip
    for j, ((cl, el), idx) in enumerate(picks.items()):
        d = _load(traces, idx, study)
        for i in range(3):
            ax = axes[i, j]
            if d is None:
                ax.text(0.5, 0.5, "diverged or not run", ha="center", transform=ax.transAxes)
                continue
            w = d["time"] <= t_end
            ax.plot(d["time"][w], d["tau"][w, i], lw=0.8)
            lim = float(d["tau_max"][i])
            if math.isfinite(lim):
                ax.axhline(lim, ls="--", c="r", lw=0.6)
                ax.axhline(-lim, ls="--", c="r", lw=0.6)
            ax.set_ylabel(f"τ{i + 1}, N m", fontsize=7)
        axes[0, j].set_title(f"{el}\n{cl}", fontsize=8)
        axes[-1, j].set_xlabel("t, s", fontsize=7)
    fig.suptitle("applied torque under saturation (limits dashed)"
                 + (" (QUICK study)" if quick else ""), fontsize=9)  # fmt: skip
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
    return path


def encoder_figure(path: Path, traces: Path, picks: dict, resolution: np.ndarray,
                   quick: bool, *, study: str = "") -> Path:  # fmt: skip
    """Tracking error |q - q_d| of each joint, ideal sensor against quantized encoders.

    Parameters
    ----------
    path : Path
        The PNG to write.
    traces : Path
        The folder of the traced runs.
    picks : dict
        controller label -> {"ideal": spec, "encoder": spec} (RunSpec or None).
    resolution : ndarray
        The encoder resolution per joint, rad (drawn as a dotted line).
    quick : bool
        Mark the figure as from a quick study.
    study : str
        The study's fingerprint, which each trace must record.

    Returns
    -------
    Path
        ``path``, written.

    Raises
    ------
    TraceError
        If a trace is unreadable or not its run's (:func:`.traces.load_trace`).
    """
    plt = _plt()
    fig, axes = plt.subplots(3, max(1, len(picks)), figsize=(4.2 * max(1, len(picks)), 6.5),
                             squeeze=False, sharex=True)  # fmt: skip
    for j, (el, idx) in enumerate(picks.items()):
        for name, style in (("ideal", "-"), ("encoder", "-")):
            d = _load(traces, idx.get(name), study)
            if d is None:  # only a finished run leaves a trace
                if idx.get(name) is not None:
                    axes[0, j].text(0.98, 0.9 if name == "ideal" else 0.78,
                                    f"{name}: no trace (the run diverged or failed)",
                                    transform=axes[0, j].transAxes, ha="right", fontsize=7,
                                    color="C3")  # fmt: skip
                continue
            for i in range(3):
                ax = axes[i, j]
                ax.semilogy(d["time"], np.abs(d["error"][:, i]) + 1e-12, style, lw=0.6,
                            label=name)  # fmt: skip
        for i in range(3):
            axes[i, j].axhline(resolution[i], ls=":", c="k", lw=0.8)
            axes[i, j].set_ylabel(f"|ε{i + 1}|, rad", fontsize=7)
        axes[0, j].set_title(el, fontsize=8)
        if axes[0, j].get_legend_handles_labels()[0]:  # a controller not in the study: no lines
            axes[0, j].legend(fontsize=6)
        axes[-1, j].set_xlabel("t, s", fontsize=7)
    fig.suptitle("tracking error, ideal sensor vs quantized encoders (dotted: one count)"
                 + (" (QUICK study)" if quick else ""), fontsize=9)  # fmt: skip
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
    return path
