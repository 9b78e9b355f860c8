"""A user's own compiled law, disturbance or robot kernel runs in the loop, allocations and all.

The loop is compiled without numba's reference counting (see fosmc._inline);
kernels that are not marked allocation-free must be called with reference
counting of their own. Each test runs a user kernel that allocates arrays
against a built-in kernel that computes the same thing without allocating.
"""

import dataclasses

import numpy as np
from numba import njit

import fosmc
from fosmc import _inline, control, robots, scenarios
from fosmc.law import ControllerKernel
from fosmc.robots.kernels import akb_mass_bias, tree_mass_bias

SC = scenarios.paper_case(2, 0.3)


@njit
def allocating_pd_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """Computed-torque PD written with array expressions (each one allocates)."""
    e = q - qr
    ed = qd - qdr
    s[:] = ed + (g[0] / g[1]) * e
    tau[:] = M @ (qddr - g[1] * ed - g[0] * e) + h


@dataclasses.dataclass(frozen=True)
class AllocatingPD(control.ComputedTorquePD):
    """ComputedTorquePD with the law above."""

    def lower(self, n_dof, control_dt, horizon):
        k = super().lower(n_dof, control_dt, horizon)
        return ControllerKernel(allocating_pd_law, k.gains, k.ops, k.adapt)


def test_user_law_that_allocates_equals_the_builtin_law():
    a = fosmc.simulate(robots.Puma560(), control.ComputedTorquePD(), SC, control_dt=1e-3)
    b = fosmc.simulate(robots.Puma560(), AllocatingPD(), SC, control_dt=1e-3)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.tau, a.tau, rtol=1e-9, atol=1e-8)


@njit
def allocating_disturbance(t, q, qd, p, out):
    """τ_d of Section 5 alone, written with array expressions."""
    out[:] = p[1] * np.array([20.5, 21.1, 10.15]) * np.sin(qd)


def test_user_disturbance_that_allocates_equals_the_builtin_one():
    builtin = SC.replace(external_params=np.array([0.0, 1.0]))  # τ_d only
    user = builtin.replace(external=allocating_disturbance)
    c = control.ComputedTorquePD()  # the least a loop inlines: the user's loop compiles faster
    a = fosmc.simulate(robots.Puma560(), c, builtin, control_dt=1e-3)
    b = fosmc.simulate(robots.Puma560(), c, user, control_dt=1e-3)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-10)


@njit
def allocating_mass_bias(p, q, qd, M, h):
    """The AKB kernel, with a gratuitous allocation."""
    extra = np.zeros(q.shape[0])
    akb_mass_bias(p, q, qd, M, h)
    h += extra


class _GenericPuma(robots.Puma560):
    def kernel(self):
        return super().kernel()._replace(forward=None)


class _AllocatingPuma(robots.Puma560):
    def kernel(self):
        return super().kernel()._replace(mass_bias=allocating_mass_bias, forward=None)


def test_user_robot_kernel_that_allocates_equals_the_builtin_one():
    """Plant (through the generic forward dynamics) and nominal model both allocate."""
    c = control.ComputedTorquePD()  # as above
    a = fosmc.simulate(_GenericPuma(), c, SC, control_dt=1e-3)
    b = fosmc.simulate(_AllocatingPuma(), c, SC, control_dt=1e-3)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-10)


def test_own_nrt_recompiles_only_unmarked_kernels():
    assert _inline.own_nrt(akb_mass_bias) is akb_mass_bias  # marked allocation-free
    assert _inline.own_nrt(tree_mass_bias) is tree_mass_bias  # sets _nrt itself
    k = _inline.own_nrt(allocating_mass_bias)
    assert k is not allocating_mass_bias
    assert k.targetoptions["_nrt"] is True
    assert k.py_func is allocating_mass_bias.py_func
    assert _inline.own_nrt(allocating_mass_bias) is k  # once per process
