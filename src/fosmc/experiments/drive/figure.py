"""The figure of the real-drive fronts: steady RMS against chattering, per controller."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..._io import atomic_savefig

__all__ = ["fronts_figure"]


def fronts_figure(data: dict, path: str | Path) -> Path:
    """Every controller's front: worst-seed steady RMS against chattering, coloured by saturation.

    Parameters
    ----------
    data : dict
        The search's data.
    path : path
        The figure's file.

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(data["controllers"])
    fig, axes = plt.subplots(
        1,
        len(names),
        figsize=(2.9 * len(names) + 1.0, 3.4),
        sharex=True,
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    ref = data["reference"]
    for ax, name in zip(axes[0], names, strict=True):
        pts = data["controllers"][name]["front"]
        x = np.array([p["metrics"]["chattering_steady_worst"] for p in pts])
        y = np.array([p["metrics"]["rms_steady_worst"] for p in pts])
        c = np.array([max(p["metrics"]["saturated_seconds_worst"], 1e-4) for p in pts])
        if len(pts):
            sc = ax.scatter(x, y, c=np.log10(c), s=10, cmap="viridis", vmin=-4, vmax=1.3)
        ax.plot([ref["chattering_steady"]], [ref["rms_steady"]], "r*", ms=10, label="reference")
        ax.axvline(ref["chattering_steady"] / 10, color="r", lw=0.7, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("steady chattering, N m/s")
    axes[0][0].set_ylabel("steady RMS, rad (worst seed)")
    axes[0][0].legend(fontsize=7, loc="lower left")
    if any(data["controllers"][n]["front"] for n in names):
        fig.colorbar(sc, ax=axes[0].tolist(), label="log10 time saturated, s", shrink=0.9, pad=0.01)
    out = atomic_savefig(fig, Path(path), dpi=110)
    plt.close(fig)
    return out
