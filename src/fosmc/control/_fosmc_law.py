r"""The compiled control law of FoFxNTSM and AFoFxNTSM, eqs. (9), (19)–(21), (32)–(34).

Notation: ``sig^p(x) = |x|^p sign(x)`` elementwise (the paper's printed
``δ1^(1/β1) √|ε| sign(ε)`` is δ1 sig^β1(ε), as its eq. (10) confirms),

  s   = ε̇ + δ1 sig^β1(ε) + δ2 sig^β2(ε) + δ3 D^(α-1) ε                      (9)
  τ   = -M̂ { ∂̂ + δ1 K(ε) ε̇ + β2 δ2 |ε|^(β2-1) ε̇ + δ3 D^α ε
             + (ι1 + ι2‖q‖ + ι3‖q̇‖²) sign(s) + δ4 sig^ζ1(s) + δ5 sig^ζ2(s)
             + δ6 D^α1 sign(s) }                                         (19)–(21)
  ∂̂   = -M̂⁻¹ (Ĉ q̇ + Ĝ) - q̈_d                                              (7)

so that τ = ĥ + M̂ (q̈_d - {…}) with ĥ = Ĉ q̇ + Ĝ of the nominal model; no
inverse of M̂ is formed. In AFoFxNTSM (32)–(33) the estimates l̂1..l̂3 replace
ι1..ι3, and the dead-zone law (34), dl̂_i/dt = γ_i ‖s‖ Δω_i if ‖s‖ > ω, with
Δω = [1, ‖q‖, ‖q̇‖²], is integrated by forward Euler at the control rate.

The guard of K(ε) = β1 |ε|^(β1-1) (singular at ε = 0 for β1 < 1):
K = β1 max(|ε|, guard)^(β1-1), and K = 0 where ε = 0 exactly, as in the paper.
The same guard is applied to |ε|^(β2-1), which is regular (β2 > 1).

Gain vector layout (``GAINS`` below names the slots).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._inline import allocation_free
from ..fractional._kernels import FASTMATH, soe_step_inline, stream_step
from ._common import model_torque

GAINS = (
    "delta1", "delta2", "delta3", "delta4", "delta5", "delta6",
    "beta1", "beta2", "zeta1", "zeta2",
    "iota1", "iota2", "iota3",
    "gamma1", "gamma2", "gamma3", "omega",
    "guard", "adaptive", "control_dt", "integer",
)  # fmt: skip
IDX = {name: i for i, name in enumerate(GAINS)}


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _step(coef, state, x, out, soe):
    """Advance a fractional operator; ``soe`` is a compile-time constant of the caller."""
    if soe:
        soe_step_inline(coef, state, x, out)
    else:
        stream_step(coef, state, x, out)


@allocation_free
@njit(cache=True, fastmath=FASTMATH)
def fosmc_law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """One tick of the law. Updates the fractional states in ``ops`` and ``adapt`` in place.

    Any fractional method; :func:`fosmc_law_soe` is the same law for SOE operators.

    Parameters
    ----------
    g : gains, see ``GAINS``.
    ops : tuple of 6 arrays: coefficients and states of D^(α-1) ε, D^α ε, D^α1 sign(s).
    q, qd : measured joint state (n,).
    qr, qdr, qddr : reference q_d, q̇_d, q̈_d (n,).
    M, h : nominal M̂(q) (n, n) and ĥ = Ĉ q̇ + Ĝ (n,).
    adapt : l̂1..l̂3 (3,), the adaptive estimates (unused if g["adaptive"] == 0).
    tau, s : outputs (n,): the torque and the sliding variable.
    scratch : (5, n) work array.
    """
    _law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch, False)


@allocation_free
@njit(cache=True, fastmath=FASTMATH)
def fosmc_law_soe(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch):
    """:func:`fosmc_law` when the three operators are SOE of non-zero order.

    The operators are advanced with no dispatch on their method, inlined; see
    :func:`fosmc.fractional._kernels.soe_step_inline` for the measured gain.
    """
    _law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch, True)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _law(g, ops, q, qd, qr, qdr, qddr, M, h, adapt, tau, s, scratch, soe):
    """The body of both; ``soe`` is a constant, so LLVM drops the other branch."""
    n = q.shape[0]
    d1, d2, d3, d4, d5, d6 = g[0], g[1], g[2], g[3], g[4], g[5]
    b1, b2, z1, z2 = g[6], g[7], g[8], g[9]
    guard = g[17]
    e = scratch[0]
    ed = scratch[1]
    fi = scratch[2]  # D^(α-1) ε
    fd = scratch[3]  # D^α ε
    fs = scratch[4]  # D^α1 sign(s), then the bracket {…}
    for i in range(n):
        e[i] = q[i] - qr[i]
        ed[i] = qd[i] - qdr[i]
    if g[20] != 0.0:  # integer order, α = 1: D^0 ε = ε and D^1 ε = ε̇
        for i in range(n):
            fi[i] = e[i]
            fd[i] = ed[i]
    else:
        _step(ops[0], ops[1], e, fi, soe)
        _step(ops[2], ops[3], e, fd, soe)
    # Powers of |ε| and |s| through one log each: |x|^p = exp(p log|x|).
    nq = 0.0
    nqd2 = 0.0
    for i in range(n):
        nq += q[i] * q[i]
        nqd2 += qd[i] * qd[i]
    nq = nq**0.5
    if g[18] != 0.0:
        l1, l2, l3 = adapt[0], adapt[1], adapt[2]
    else:
        l1, l2, l3 = g[10], g[11], g[12]
    bound = l1 + l2 * nq + l3 * nqd2
    ns = 0.0
    for i in range(n):
        ae = abs(e[i])
        if ae == 0.0:
            p1 = p2 = k1 = k2 = 0.0
        else:
            le = np.log(ae)
            p1 = np.exp(b1 * le)  # |ε|^β1
            p2 = np.exp(b2 * le)  # |ε|^β2
            k2 = b2 * p2 / ae  # β2 |ε|^(β2-1)
            k1 = b1 * (p1 / ae if ae >= guard else np.exp((b1 - 1.0) * np.log(guard)))  # K(ε)
        sg = 1.0 if e[i] > 0 else -1.0
        s[i] = ed[i] + sg * (d1 * p1 + d2 * p2) + d3 * fi[i]  # (9)
        ns += s[i] * s[i]
        fs[i] = (d1 * k1 + d2 * k2) * ed[i] + d3 * fd[i]
    ns = ns**0.5
    sgn = scratch[0]  # ε is not needed past this point
    for i in range(n):
        sgn[i] = 1.0 if s[i] > 0 else (-1.0 if s[i] < 0 else 0.0)
    if d6 != 0.0:
        _step(ops[4], ops[5], sgn, scratch[2], soe)  # D^α1 sign(s), into scratch[2]
    else:
        scratch[2][:] = 0.0
    for i in range(n):
        a_s = abs(s[i])
        if a_s > 0.0:
            ls = np.log(a_s)
            reach = d4 * np.exp(z1 * ls) + d5 * np.exp(z2 * ls)
        else:
            reach = 0.0
        fs[i] += (bound + reach) * sgn[i] + d6 * scratch[2][i]
        scratch[1][i] = qddr[i] - fs[i]
    model_torque(M, h, scratch[1], tau)  # τ = ĥ + M̂ (q̈_d - {…})
    if g[18] != 0.0 and ns > g[16]:  # (34), dead zone ‖s‖ <= ω
        dt = g[19]
        adapt[0] += dt * g[13] * ns
        adapt[1] += dt * g[14] * ns * nq
        adapt[2] += dt * g[15] * ns * nqd2
