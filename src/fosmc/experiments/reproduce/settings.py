"""The settings of a reproduction: :class:`ReproduceSettings`, the full run and the quick one.

They fix the horizon, steps and start-up window of Figures 2-12, the
fixed-time check, the figure format, the fair-search data and the worker
processes; :meth:`ReproduceSettings.base` is the base setting of the verdicts.
"""

from __future__ import annotations

import dataclasses
import os

from ... import metrics
from ..paper.robustness import Setting
from ..runs.runner import Executor

__all__ = ["ReproduceSettings"]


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
        Processes besides this one: the study runner's pool, which runs every
        task of the reproduction, has ``workers + 1`` (default: the cores but
        one, at least 1, so a pool of every core); 0 runs everything in this
        process. Results do not depend on it.
    scheduler : str, optional
        ``"local"`` (a Dask LocalCluster of ``workers + 1``) or a Dask
        scheduler's address; default the process pool.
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
    scheduler: str | None = None

    @classmethod
    def quick(cls, fmt: str = "png") -> ReproduceSettings:
        """A short, coarse run for CI (same structure, fewer steps).

        Returns
        -------
        ReproduceSettings
            Settings marked quick (``is_quick``).
        """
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
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise TypeError(f"scheduler must be None or a string, got {self.scheduler!r}")
        if not 0 < self.t_w < self.horizon:
            raise ValueError(f"t_w must lie in (0, horizon = {self.horizon:g}), got {self.t_w!r}")

    def executor(self) -> Executor:
        """Where the reproduction's tasks run (:class:`~fosmc.experiments.runs.Executor`).

        Returns
        -------
        Executor
            This process (``workers`` 0, no scheduler), else a pool or a Dask cluster.
        """
        if self.scheduler is None and self.workers == 0:
            return Executor("serial", batch_size=1)
        remote = self.scheduler not in (None, "serial", "local")
        return Executor(self.scheduler, None if remote else self.workers + 1, batch_size=1)

    def base(self) -> Setting:
        """The base setting of the verdicts.

        Returns
        -------
        Setting
            This run's control period and horizon, SOE, the first sample at t = h and the
            literal q(0).
        """
        return Setting(
            f"base: control_dt {self.control_dt:g} s, SOE, first sample at t = h, "
            f"{self.horizon:g} s, literal q(0)",
            control_dt=self.control_dt,
            horizon=self.horizon,
        )
