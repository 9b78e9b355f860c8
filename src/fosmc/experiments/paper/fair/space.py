"""The search space of the fair search: which controllers, which gains, from where.

:data:`CASES` lists the controllers compared in each case of the paper and
:data:`PROPOSED` the paper's method of each; :data:`SPACES` the searched gains
of each controller (a :class:`Param` box per gain); :func:`start_controller`
the gains each study starts from; :func:`build_controller` maps searched
values to a controller and :func:`paper_params` the start gains back to them.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .... import control, robots, scenarios

__all__ = [
    "ATDENTSM_START",
    "CASES",
    "PROPOSED",
    "SPACES",
    "Param",
    "build_controller",
    "paper_params",
    "start_controller",
]

# The controllers compared in each case: the paper's method first, then the others.
CASES: dict[int, tuple[str, ...]] = {
    1: ("FoFxNTSM", "ATDENTSM"),
    2: ("AFoFxNTSM", "FoFxNTSM", "ATDENTSM"),
}
PROPOSED = {1: "FoFxNTSM", 2: "AFoFxNTSM"}


@dataclasses.dataclass(frozen=True)
class Param:
    """One searched gain: the interval [lo, hi], log-uniform if ``log``.

    Attributes
    ----------
    lo, hi : float
        The interval's ends.
    log : bool
        Whether the search draws log-uniformly (else uniformly).
    """

    lo: float
    hi: float
    log: bool = True


_SURFACE = {
    "delta1": Param(0.5, 50.0),
    "delta2": Param(0.5, 50.0),
    "delta3": Param(0.5, 50.0),
    "beta1": Param(0.5, 0.95, False),
    "beta2": Param(1.1, 2.5, False),
    "alpha": Param(0.5, 0.99, False),
    "delta4": Param(1.0, 500.0),
    "delta5": Param(1.0, 500.0),
    "delta6": Param(1e-3, 10.0),
    "zeta1": Param(0.3, 0.95, False),
    "zeta2": Param(1.05, 2.5, False),
    "alpha1": Param(0.0, 0.9, False),
}
# ``gamma`` is γ1 = γ2 = γ3 of eq. (34), as in the paper; ``m1..m3`` scale M̄ of ATDENTSM
# relative to the diagonal of M(q(0)) of the AKB PUMA.
SPACES: dict[str, dict[str, Param]] = {
    "AFoFxNTSM": {**_SURFACE, "gamma": Param(1e-4, 10.0), "omega": Param(1e-3, 1.0)},
    "FoFxNTSM": {
        **_SURFACE,
        "iota1": Param(1e-4, 10.0),
        "iota2": Param(1e-4, 10.0),
        "iota3": Param(1e-4, 10.0),
    },
    "ATDENTSM": {
        "beta": Param(1.0, 1e3),
        "rho": Param(1.05, 1.95, False),
        "gamma": Param(1.0, 1e6),
        "epsilon": Param(1e-5, 1e-1),
        "phi": Param(1e-4, 1.0),
        "m1": Param(0.1, 2.0),
        "m2": Param(0.1, 2.0),
        "m3": Param(0.1, 2.0),
    },
}


# The starting point of the ATDENTSM search: the gains of the earlier RMS-only random
# search (tools/tune_atdentsm.py of 2026-12-13, since removed), frozen here so that the
# fair search does not depend on what ATDENTSM.paper() returns later.
ATDENTSM_START: dict[str, Any] = {
    "beta": 100.2,
    "rho": 1.458,
    "gamma": 1.617e5,
    "epsilon": 4.68e-3,
    "phi": 0.0595,
    "mbar": (3.365, 8.068, 0.6986),
}


def start_controller(name: str) -> control.Controller:
    """The gains each study starts from: ``.paper()``, or :data:`ATDENTSM_START` for ATDENTSM.

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.

    Returns
    -------
    Controller
        The start gains of the study of ``name``.
    """
    if name == "ATDENTSM":
        return control.ATDENTSM(**ATDENTSM_START)
    return control.get(name).paper()


def _diag_m0() -> np.ndarray:
    sc = scenarios.paper_case(2, 1.0)
    return np.diag(robots.Puma560().mass_matrix(sc.q0))


def build_controller(name: str, params: dict[str, float]) -> control.Controller:
    """The controller ``name`` at its start gains with the searched ``params`` applied.

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.
    params : dict
        Values of the searched gains (the keys of ``SPACES[name]``, or a subset).

    Returns
    -------
    Controller
        Validated; ``gamma`` of AFoFxNTSM sets γ1 = γ2 = γ3, ``m1..m3`` of
        ATDENTSM set M̄ = m ⊙ diag M(q(0)).
    """
    if name not in SPACES:
        raise ValueError(f"no search space for {name!r}; valid are {', '.join(SPACES)}")
    unknown = set(params) - set(SPACES[name])
    if unknown:
        raise ValueError(f"unknown gains for {name}: {', '.join(sorted(unknown))}")
    g = {k: float(v) for k, v in params.items()}
    if name == "AFoFxNTSM" and "gamma" in g:
        gam = g.pop("gamma")
        g |= {"gamma1": gam, "gamma2": gam, "gamma3": gam}
    if name == "ATDENTSM" and any(k in g for k in ("m1", "m2", "m3")):
        base = start_controller(name)
        d = _diag_m0()
        m = [g.pop(f"m{j + 1}", base.mbar[j] / d[j]) for j in range(3)]
        g["mbar"] = tuple(float(v * d[j]) for j, v in enumerate(m))
    return start_controller(name).replace(**g)


def paper_params(name: str) -> dict[str, float]:
    """The searched gains of :func:`start_controller` (the first, enqueued trial of a study).

    Parameters
    ----------
    name : str
        A controller of :data:`SPACES`.

    Returns
    -------
    dict
        Searched gain name -> its start value, clipped to the search space.
    """
    c = start_controller(name)
    out = {}
    for k in SPACES[name]:
        if k == "gamma" and name == "AFoFxNTSM":
            out[k] = c.gamma1
        elif k in ("m1", "m2", "m3"):
            j = int(k[1]) - 1
            out[k] = float(c.mbar[j] / _diag_m0()[j])
        else:
            out[k] = float(getattr(c, k))
    # Clip into the box (FoFxNTSM's ι = 0 lies below its log range).
    return {k: min(max(v, SPACES[name][k].lo), SPACES[name][k].hi) for k, v in out.items()}
