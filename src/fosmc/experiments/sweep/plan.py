"""The run plan of a sweep, and what each run draws when it starts.

The plan is the cartesian product of the grid axes, each point repeated
``runs`` times. Run ``i`` has its own random generator, the ``i``-th child
of ``SeedSequence(seed)``, so that a run gives the same result wherever and
whenever it is executed. The plan draws the run's random axes from it; the
run itself then draws, from the same generator and in this order: the
robot's parameter perturbation (``robot.perturbed(rng, p)``, owned and
documented by each robot), the disturbance and uncertainty scales, and the
initial offset of each of the robot's joints. The spec holds the
generator's state between the two, which keeps it of one size for every
robot.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import scenarios
from ...robots import Manipulator
from .registry import make_robot, with_friction

if TYPE_CHECKING:
    from ...scenarios import Scenario

__all__ = ["RunDraws", "RunSpec", "nominal_setup", "plan_runs", "run_setup"]

# ``sw`` below is a :class:`~fosmc.experiments.sweep.Sweep`, typed Any: the Sweep is built on
# this plan (``Sweep.plan``), so config imports plan and never the reverse, not even for hints.


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run (JSON-serialisable).

    Parameters
    ----------
    index : int
        The run's index in the plan.
    seed : int
        The seed of the run's simulation (measurement noise).
    gains : dict
        The run's gains over the controller's ``.paper()``.
    draws : dict
        The state of the run's generator once its random axes are drawn
        (``numpy.random.PCG64().state``): the robot's perturbation, the scales
        and the initial offset are drawn from it by :func:`run_setup`.
    """

    index: int
    seed: int
    gains: dict
    draws: dict

    def generator(self) -> np.random.Generator:
        """A generator at the state :attr:`draws` (a new one at each call).

        Returns
        -------
        numpy.random.Generator
            The run's generator, positioned after its random axes.
        """
        bits = np.random.PCG64()
        bits.state = self.draws
        return np.random.Generator(bits)


@dataclasses.dataclass(frozen=True)
class RunDraws:
    """What a run drew when it started, and what it simulates.

    Parameters
    ----------
    plant : Manipulator
        The true (perturbed) plant.
    nominal : Manipulator
        The model the controller is given.
    scenario : Scenario
        The reference, disturbances and initial state.
    disturbance_scale, uncertainty_scale : float
        The scaling of τ_d and τ_f (1 outside the paper's case).
    """

    plant: Manipulator
    nominal: Manipulator
    scenario: Scenario
    disturbance_scale: float
    uncertainty_scale: float


def _product(lists: Sequence[Sequence]) -> Iterable[tuple]:
    if not lists:
        yield ()
        return
    for head in lists[0]:
        for tail in _product(lists[1:]):
            yield (head, *tail)


def plan_runs(sw: Any) -> list[RunSpec]:
    """Every run of the sweep, in index order (deterministic).

    Parameters
    ----------
    sw : Sweep
        A validated sweep.

    Returns
    -------
    list of RunSpec
        ``sw.n_runs`` specs, run 0 first.
    """
    keys = list(sw.grid)
    points = [dict(zip(keys, combo, strict=True)) for combo in _product([sw.grid[k] for k in keys])]
    children = np.random.SeedSequence(sw.seed).spawn(sw.n_runs)
    specs = []
    for idx, child in enumerate(c for c in children):
        rng = np.random.default_rng(child)
        gains = dict(sw.gains) | points[idx // sw.runs]
        for k, (lo, hi, log) in sw.random.items():
            u = rng.uniform(math.log(lo), math.log(hi)) if log else rng.uniform(lo, hi)
            gains[k] = float(math.exp(u)) if log else float(u)
        specs.append(RunSpec(index=idx, seed=int(child.generate_state(1)[0]), gains=gains,
                             draws=rng.bit_generator.state))  # fmt: skip
    return specs


def _scenario(sw: Any, n_dof: int, rng: np.random.Generator | None) -> tuple[Scenario, float,
                                                                               float]:  # fmt: skip
    if sw.scenario == "joint_sinusoid":
        sc = scenarios.joint_sinusoid(n_dof, horizon=sw.horizon)
        if rng is not None and sw.initial_error > 0:
            offset = rng.uniform(-sw.initial_error, sw.initial_error, n_dof)
            sc = sc.replace(q0=sc.q0 + offset)
        return sc, 1.0, 1.0
    sc = scenarios.paper_case(sw.case, sw.horizon)
    if rng is None:
        return sc, 1.0, 1.0
    dist = float(rng.uniform(*sw.disturbance_scale))
    unc = float(rng.uniform(*sw.uncertainty_scale))
    offset = rng.uniform(-sw.initial_error, sw.initial_error, n_dof)
    ext = np.array([unc, dist]) * (sw.case == 2)
    return sc.replace(q0=sc.q0 + offset, external_params=ext), dist, unc


def run_setup(sw: Any, spec: RunSpec) -> RunDraws:
    """Draw what run ``spec`` needs from its generator; build its plant and scenario.

    Parameters
    ----------
    sw : Sweep
        The sweep.
    spec : RunSpec
        One run of its plan.

    Returns
    -------
    RunDraws
        The plant, the nominal model, the scenario and the drawn scales.
    """
    rng = spec.generator()
    nominal = make_robot(sw.robot)
    plant = with_friction(nominal, sw.viscous, sw.coulomb).perturbed(rng, sw.perturbation)
    sc, dist, unc = _scenario(sw, nominal.n_dof, rng)
    return RunDraws(plant, nominal, sc, dist, unc)


def nominal_setup(sw: Any) -> RunDraws:
    """The unperturbed run of ``sw``: the plant with its friction, the scenario as it is.

    Parameters
    ----------
    sw : Sweep
        The configuration (``fosmc tune`` scores its trials on this run).

    Returns
    -------
    RunDraws
        Every scale 1, no initial offset.
    """
    nominal = make_robot(sw.robot)
    sc, dist, unc = _scenario(sw, nominal.n_dof, None)
    return RunDraws(with_friction(nominal, sw.viscous, sw.coulomb), nominal, sc, dist, unc)
