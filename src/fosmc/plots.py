"""Matplotlib figures of simulation results (computing and plotting are kept apart)."""

from __future__ import annotations

import numpy as np

from .sim.result import SimulationResult

JOINTS = ("joint 1", "joint 2", "joint 3", "joint 4", "joint 5", "joint 6", "joint 7")


def plot_result(res: SimulationResult):
    """Four panels: positions and reference, tracking errors, torques, sliding variables.

    Parameters
    ----------
    res : SimulationResult
        The run; its ``settings`` name the controller and scenario in the title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If a trace holds a non-finite value (matplotlib would leave a silent gap).
    """
    for name in ("time", "q", "q_ref", "tau", "s"):
        a = np.asarray(getattr(res, name))
        if not np.all(np.isfinite(a)):
            bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
            raise ValueError(f"res.{name} must be finite to be plotted; entry {bad} is {a[bad]}")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True, layout="constrained")
    n = res.q.shape[1]
    colors = [f"C{j}" for j in range(n)]
    for j in range(n):
        axes[0].plot(res.time, res.q[:, j], color=colors[j], label=f"{JOINTS[j]}")
        axes[0].plot(res.time, res.q_ref[:, j], color=colors[j], ls="--", lw=0.8)
        axes[1].plot(res.time, res.error[:, j], color=colors[j], label=JOINTS[j])
        axes[2].plot(res.time, res.tau[:, j], color=colors[j], label=JOINTS[j])
        axes[3].plot(res.time, res.s[:, j], color=colors[j], label=JOINTS[j])
    labels = ("q (rad), dashed: q_d", "error ε (rad)", "torque τ (N m)", "sliding variable s")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncols=n)
    tau = np.abs(res.tau)
    if tau.max() > 20 * np.percentile(tau, 99):  # a start-up spike: show the steady part
        axes[2].set_ylim(-np.percentile(tau, 99) * 1.5, np.percentile(tau, 99) * 1.5)
        axes[2].set_title("start-up peak clipped from view", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{res.settings.get('controller')} — {res.settings.get('scenario')}")
    return fig


def _clip(ax, series: list[tuple[np.ndarray, np.ndarray]], percentile: float, unit: str) -> None:
    """Limit the y range to 1.5x the percentile of |y|; say what was cut, and where."""
    lim = max(np.percentile(np.abs(y), percentile) for _, y in series)
    peak_t, peak = max(((t[np.argmax(np.abs(y))], float(np.max(np.abs(y)))) for t, y in series),
                       key=lambda p: p[1])  # fmt: skip
    if lim <= 0 or peak <= 1.5 * lim:
        return
    ax.set_ylim(-1.5 * lim, 1.5 * lim)
    ax.text(0.01, 0.97, f"clipped: peak |y| = {peak:.4g} {unit} at t = {peak_t:.3g} s",
            transform=ax.transAxes, fontsize=7, va="top", ha="left",
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.9})  # fmt: skip


def overlay(
    results: dict[str, SimulationResult],
    signal: str,
    ylabel: str,
    title: str = "",
    *,
    reference: bool = False,
    clip_percentile: float | None = None,
    symlog: float | None = None,
    zoom: tuple[float, float] | None = None,
    unit: str = "",
):
    """One panel per joint, one line per run: ``signal`` is a result attribute.

    The legend sits below the panels, off the data.

    Parameters
    ----------
    results : dict
        Label -> result; every result must have the same number of joints.
    signal : str
        ``"q"``, ``"error"``, ``"tau"``, ``"s"`` or ``"adaptive"``.
    ylabel, title : str
        Axis label (with units) and figure title.
    reference : bool
        Also draw q_d (dashed, black) from the first result.
    clip_percentile : float, optional
        Limit the y range to 1.5x this percentile of |y|, so that start-up peaks
        do not hide the rest; the panel then states the peak it cut and when.
    symlog : float, optional
        Use a symmetric log scale with this linear threshold.
    zoom : (t0, t1), optional
        Add a column of panels with the window [t0, t1] on a linear scale of
        its own (the steady part, after the start-up).
    unit : str
        Unit of the signal, for the clipping note.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not shown or saved).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    first = next(iter(results.values()))
    n = getattr(first, signal).shape[1]
    cols = 1 if zoom is None else 2
    fig, grid = plt.subplots(n, cols, figsize=(8 + 3.5 * (cols - 1), 2.4 * n + 1.0), sharex="col",
                             layout="constrained", squeeze=False,
                             width_ratios=[2.2, 1.0][:cols])  # fmt: skip
    axes = grid[:, 0]
    for k, (label, res) in enumerate(results.items()):
        y = getattr(res, signal)
        for j in range(n):  # the first run is drawn on top: it is the one under study
            axes[j].plot(res.time, y[:, j], color=f"C{k}", lw=1.1, label=label if j == 0 else None,
                         zorder=len(results) - k + 2)  # fmt: skip
            if zoom is not None:
                w = (res.time >= zoom[0]) & (res.time <= zoom[1])
                grid[j, 1].plot(res.time[w], y[w, j], color=f"C{k}", lw=0.9,
                                zorder=len(results) - k + 2)  # fmt: skip
    if reference:
        for j in range(n):
            axes[j].plot(first.time, first.q_ref[:, j], "k--", lw=0.9,
                         label="desired q_d" if j == 0 else None)  # fmt: skip
    for j in range(n):
        name = JOINTS[j] if signal != "adaptive" else f"estimate {j + 1}"
        axes[j].set_ylabel(f"{name}\n{ylabel}")
        axes[j].grid(alpha=0.3)
        if clip_percentile is not None:
            series = [(r.time, getattr(r, signal)[:, j]) for r in results.values()]
            _clip(axes[j], series, clip_percentile, unit)
        if symlog is not None:
            axes[j].set_yscale("symlog", linthresh=symlog)
        if zoom is not None:
            grid[j, 1].grid(alpha=0.3)
            grid[j, 1].tick_params(labelsize=7)
    if zoom is not None:
        grid[0, 1].set_title(f"zoom: t in [{zoom[0]:g}, {zoom[1]:g}] s, linear scale", fontsize=8)
        grid[-1, 1].set_xlabel("time (s)")
    fig.legend(loc="outside lower center", ncols=min(4, len(results) + int(reference)),
               fontsize=8, frameon=False)  # fmt: skip
    axes[-1].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    return fig


def small_multiples(
    results: dict[str, SimulationResult],
    signal: str,
    ylabel: str,
    title: str = "",
    *,
    clip_percentile: float | None = None,
    unit: str = "",
):
    """A grid of panels, one row per joint and one column per run (for many runs).

    Each run gets its own column with the same y range per joint, instead of
    eight lines drawn over each other.

    Parameters
    ----------
    results : dict
        Label -> result; every result must have the same number of joints.
    signal : str
        ``"q"``, ``"error"``, ``"tau"``, ``"s"`` or ``"adaptive"``.
    ylabel, title : str
        Axis label (with units) and figure title.
    clip_percentile : float, optional
        As for :func:`overlay`, over every run of a row.
    unit : str
        Unit of the signal, for the clipping note.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not shown or saved).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    first = next(iter(results.values()))
    n, m = getattr(first, signal).shape[1], len(results)
    fig, axes = plt.subplots(n, m, figsize=(2.2 * m + 1.0, 1.9 * n + 0.9), sharex=True,
                             sharey="row", layout="constrained", squeeze=False)  # fmt: skip
    for k, (label, res) in enumerate(results.items()):
        y = getattr(res, signal)
        axes[0, k].set_title(label, fontsize=8)
        for j in range(n):
            axes[j, k].plot(res.time, y[:, j], color=f"C{k}", lw=0.9)
            axes[j, k].grid(alpha=0.3)
            axes[j, k].tick_params(labelsize=7)
        axes[-1, k].set_xlabel("time (s)", fontsize=8)
    for j in range(n):
        axes[j, 0].set_ylabel(f"{JOINTS[j]}\n{ylabel}", fontsize=8)
        if clip_percentile is not None:
            series = [(r.time, getattr(r, signal)[:, j]) for r in results.values()]
            _clip(axes[j, 0], series, clip_percentile, unit)
    if title:
        fig.suptitle(title)
    return fig
