"""robot.perturbed(rng, scale): explicit generator, documented draws, physical results.

The AKB PUMA's draws and products are those of ``fosmc sweep``: checked bit
for bit against a copy of the code path of the first release (``Sweep.plan``
and ``_robot`` of ``experiments/sweep.py`` at commit f82801a), and against the
sweep's plant today (``experiments.sweep.plan.run_setup``, which calls ``perturbed``),
so that the sweep's Monte Carlo results stay those of the first release.
"""

import numpy as np
import pytest

from fosmc.robots import Puma560

from .conftest import ROBOTS

FIELDS = ("inertia_constants", "motor_inertia", "gravity_terms", "viscous", "coulomb")
VISCOUS, COULOMB = (1.5, 2.0, 0.7), (0.4, 0.3, 0.2)


def _same_akb(a, b):
    for name in FIELDS:
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert a.kernel().params.tobytes() == b.kernel().params.tobytes()


def _akb_of_the_first_sweep(seed, n_runs, idx, p, viscous, coulomb):
    """The plant of run ``idx`` as ``experiments/sweep.py`` at f82801a built it (no random gains).

    A copy of that code path: ``Sweep.plan`` drew the factors, ``_robot`` applied them.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(n_runs)[idx])
    inertia_scale = rng.uniform(1 - p, 1 + p, 23).tolist()
    motor_scale = rng.uniform(1 - p, 1 + p, 3).tolist()
    gravity_scale = rng.uniform(1 - p, 1 + p, 5).tolist()
    disturbance = float(rng.uniform(0.5, 1.5))  # the next draw of the plan
    fs = np.asarray(motor_scale)
    friction = {"viscous": (np.asarray(viscous) * fs).tolist() if viscous else None,
                "coulomb": (np.asarray(coulomb) * fs).tolist() if coulomb else None}  # fmt: skip
    nom = Puma560()
    plant = Puma560(nom.inertia_constants * np.asarray(inertia_scale),
                    nom.motor_inertia * np.asarray(motor_scale),
                    nom.gravity_terms * np.asarray(gravity_scale), **friction)  # fmt: skip
    return plant, disturbance


@pytest.mark.parametrize("p", [0.0, 0.2, 0.5])
@pytest.mark.parametrize("friction", [True, False])
def test_akb_equals_the_first_sweeps_code_path(p, friction):
    viscous, coulomb = (VISCOUS, COULOMB) if friction else ((), ())
    for idx in range(4):
        ref, disturbance = _akb_of_the_first_sweep(7, 4, idx, p, viscous, coulomb)
        rng = np.random.default_rng(np.random.SeedSequence(7).spawn(4)[idx])
        nominal = Puma560(viscous=viscous or None, coulomb=coulomb or None)
        _same_akb(nominal.perturbed(rng, p), ref)
        assert float(rng.uniform(0.5, 1.5)) == disturbance  # the stream goes on where it did


@pytest.mark.parametrize("p", [0.0, 0.3])
def test_akb_equals_the_sweeps_code_path_today(p):
    """The sweep's plant (``plan.run_setup``) is ``perturbed``'s, and the first release's."""
    plan = pytest.importorskip("fosmc.experiments.sweep.plan")
    from fosmc.experiments.sweep.config import Sweep

    sw = Sweep(controller="SMC", runs=3, seed=11, perturbation=p, viscous=VISCOUS,
               coulomb=COULOMB, horizon=0.2)  # fmt: skip
    for spec in plan.plan_runs(sw):
        theirs = plan.run_setup(sw, spec).plant
        _same_akb(Puma560(viscous=VISCOUS, coulomb=COULOMB).perturbed(spec.generator(), p), theirs)
        first, _ = _akb_of_the_first_sweep(11, 3, spec.index, p, VISCOUS, COULOMB)
        _same_akb(theirs, first)


def test_the_same_generator_state_gives_the_same_robot(robot):
    a = robot.perturbed(np.random.default_rng(5), 0.3)
    b = robot.perturbed(np.random.default_rng(5), 0.3)
    c = robot.perturbed(np.random.default_rng(6), 0.3)
    assert type(a) is type(robot) and a.n_dof == robot.n_dof
    ka, kb, kc = a.kernel().params, b.kernel().params, c.kernel().params
    assert ka.tobytes() == kb.tobytes() and ka.tobytes() != kc.tobytes()
    assert robot.perturbed(np.random.default_rng(5), 0.0).kernel().params.tobytes() == (
        robot.kernel().params.tobytes()
    )


def test_draws_are_documented(robot):
    """AKB: 23 + 3 + 5 draws; the others: n link factors, then n joint factors."""
    rng, ref = np.random.default_rng(9), np.random.default_rng(9)
    robot.perturbed(rng, 0.0)
    n = 31 if isinstance(robot, Puma560) else 2 * robot.n_dof
    ref.uniform(size=n)
    assert rng.bit_generator.state == ref.bit_generator.state


def test_factors_scale_link_mass_and_inertia_together():
    base = ROBOTS["puma_corke_6"]()
    base.viscous[:] = 1.0
    rng = np.random.default_rng(2)
    k, j = rng.uniform(0.6, 1.4, 6), rng.uniform(0.6, 1.4, 6)
    new = base.perturbed(np.random.default_rng(2), 0.4)
    np.testing.assert_array_equal(new.masses, base.masses * k)
    np.testing.assert_array_equal(new.inertias, base.inertias * k[:, None, None])
    np.testing.assert_array_equal(new.coms, base.coms)
    np.testing.assert_allclose(new.armature, base.armature * j, rtol=1e-15)
    np.testing.assert_array_equal(new.viscous, j)


@pytest.mark.parametrize("scale", [0.5, 0.8])
def test_perturbed_robots_stay_physical(robot, scale):
    """M symmetric positive definite at random states, for many draws."""
    rng = np.random.default_rng(13)
    q = rng.uniform(-np.pi, np.pi, (100, robot.n_dof))
    for _ in range(5):
        eig = np.linalg.eigvalsh(robot.perturbed(rng, scale).mass_matrix(q))
        assert eig.min() > 0


def test_akb_refuses_a_draw_without_a_positive_definite_m():
    """At a spread near 1 independent factors can break M: such a draw is refused."""
    rng = np.random.default_rng(0)
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (2000, 3))
    refused = 0
    for _ in range(300):
        try:
            robot = Puma560().perturbed(rng, 0.99)
        except ValueError as exc:
            assert "not positive definite" in str(exc)
            refused += 1
            continue
        assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() > 0
    assert refused > 0


@pytest.mark.parametrize("rng", [0, None, np.random.RandomState(0), np.random.PCG64(0)])
def test_only_a_generator_is_taken(rng):
    with pytest.raises(TypeError, match=r"numpy\.random\.Generator"):
        Puma560().perturbed(rng, 0.1)


@pytest.mark.parametrize("scale", [-0.1, 1.0, 1.5, float("nan"), float("inf")])
def test_scale_must_lie_in_0_1(robot, scale):
    with pytest.raises(ValueError, match=r"\[0, 1\)"):
        robot.perturbed(np.random.default_rng(0), scale)


@pytest.mark.parametrize("scale", ["0.1", True, None, [0.1]])
def test_scale_must_be_a_number(scale):
    with pytest.raises(TypeError, match="real number"):
        Puma560().perturbed(np.random.default_rng(0), scale)
