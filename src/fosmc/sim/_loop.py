"""The compiled closed loop: RK4 plant at dt, discrete controller every ``ratio`` steps.

One loop is compiled for each set of kernels (plant forward dynamics and
``mass_bias``, control law, nominal model, reference, disturbance), with the
kernels bound as globals, so that numba inlines them and no compiled function
travels as an argument. The loop's code is written once, below, as the two
templates :func:`_accel` and :func:`_run_loop`; :func:`loop_for` binds them.

Caching. A loop made only of fosmc's own kernels is written out as a small
generated module in the cache folder (``FOSMC_CACHE_DIR``, default
``~/.cache/fosmc``; set it to ``off`` to disable) and compiled there with
``cache=True``, so that later processes load it instead of compiling it again
(about 9 s). The folder's name holds a hash of fosmc's source files, so an
edit to any kernel makes a new module. Loops that involve other kernels (a
user's law or scenario, or a kernel that :func:`fosmc._inline.own_nrt`
recompiles) are compiled per process, as before: numba's cache could not tell
when such a kernel changes. (Passing kernels as arguments instead is not
cacheable either: numba's cache index, keyed by dispatcher types, breaks when a
later process adds an entry, numba issues #2956 and #9348.)
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import os
import shutil
import sys
import types
from pathlib import Path

import numpy as np
from numba import njit

from .._inline import inlined, own_nrt
from ..fractional._kernels import FASTMATH

OK, NONFINITE, Q_BOUND, TAU_BOUND = 0, 1, 2, 3

# Rows of the loop's workspace W (see workspace()): vectors of length n.
(_Q, _QD, _TAU, _S, _QR, _QDR, _QDDR, _H, _TX, _HN, _QM, _QDM, _QT, _QDT) = range(14)
_SCRATCH = 14  # 5 rows: the law's scratch
_KQ = 19  # 4 rows: RK4 stage slopes of q
_KV = 23  # 4 rows: RK4 stage slopes of q̇
_ROWS = 27

# The kernels the templates call; loop_for binds them per loop (here None, so
# that the templates read, and lint, as ordinary code).
_fwd = _law = _nominal = _mass_bias = _ref = _ext = None
ROLES = ("fwd", "law", "nominal", "mass_bias", "ref", "ext")


def workspace(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The loop's scratch: ``W`` (27, n) of vectors and ``WM`` (3, n, n): M, L, M̂.

    The caller allocates it, so that the loop allocates nothing and can be
    compiled without numba's reference counting (see :func:`loop_for`).
    """
    return np.zeros((_ROWS, n)), np.zeros((3, n, n))


# --- the templates ---------------------------------------------------------------


def _accel(pp, ep, t, q, qd, tau, M, h, L, tx, qdd):
    """q̈ of the true plant under τ + τ_f + τ_d (eq. 5); ``tx`` receives the sum."""
    _ext(t, q, qd, ep, tx)
    for i in range(q.shape[0]):
        tx[i] += tau[i]
    _fwd(_mass_bias, pp, q, qd, tx, M, h, L, qdd)


def _run_loop(
    pp, npar, rp, ep, gains, ops, adapt,
    q0, qd0, dt, ratio, n_steps, tau_max, q_bound, tau_bound, noise, seed,
    T, Q, QD, QR, TAU, S, A, W, WM,
):  # fmt: skip
    """Simulate ``n_steps`` steps; fill the output arrays; return (status, step index).

    ``pp``, ``npar``: parameters of the plant and of the nominal model; ``rp``,
    ``ep``: of the reference and of the disturbance. ``W, WM`` is
    :func:`workspace`; the loop allocates nothing.
    """
    n = q0.shape[0]
    np.random.seed(seed)  # noqa: NPY002 - numba: the legacy API is its compiled RNG
    q, qd, tau, s = W[_Q], W[_QD], W[_TAU], W[_S]
    qr, qdr, qddr = W[_QR], W[_QDR], W[_QDDR]
    h, tx, hn, qm, qdm, qt, qdt = W[_H], W[_TX], W[_HN], W[_QM], W[_QDM], W[_QT], W[_QDT]
    scratch = W[_SCRATCH : _SCRATCH + 5]
    KQ, KV = W[_KQ : _KQ + 4], W[_KV : _KV + 4]  # RK4 stage slopes of q and q̇
    M, L, Mn = WM[0], WM[1], WM[2]
    for i in range(n):
        q[i], qd[i], tau[i], s[i] = q0[i], qd0[i], 0.0, 0.0
    wait = 0  # steps until the next control tick (a counter: no integer division a step)
    for k in range(n_steps + 1):
        t = k * dt
        _ref(t, rp, qr, qdr, qddr)
        wait -= 1
        if wait < 0 and k < n_steps:
            wait = ratio - 1
            for i in range(n):  # measurement, with optional seeded noise
                nq = noise[0] * np.random.standard_normal() if noise[0] > 0 else 0.0  # noqa: NPY002
                nv = noise[1] * np.random.standard_normal() if noise[1] > 0 else 0.0  # noqa: NPY002
                qm[i] = q[i] + nq
                qdm[i] = qd[i] + nv
            _nominal(npar, qm, qdm, Mn, hn)
            _law(gains, ops, qm, qdm, qr, qdr, qddr, Mn, hn, adapt, tau, s, scratch)
            for i in range(n):
                if tau[i] > tau_max[i]:
                    tau[i] = tau_max[i]
                elif tau[i] < -tau_max[i]:
                    tau[i] = -tau_max[i]
        # record the state at t and the torque applied over [t, t + dt)
        T[k] = t
        for i in range(n):
            Q[k, i], QD[k, i], QR[k, i], TAU[k, i], S[k, i] = q[i], qd[i], qr[i], tau[i], s[i]
            if not (np.isfinite(q[i]) and np.isfinite(qd[i]) and np.isfinite(tau[i])):
                return NONFINITE, k
            if abs(q[i] - qr[i]) > q_bound:
                return Q_BOUND, k
            if abs(tau[i]) > tau_bound:
                return TAU_BOUND, k
        for j in range(adapt.shape[0]):
            A[k, j] = adapt[j]
        if k == n_steps:
            break
        # RK4 with τ held (zero-order hold). One call site of the dynamics, so that
        # the inlined forward dynamics is compiled once (a third of the compile time).
        for i in range(n):
            qt[i] = q[i]
            qdt[i] = qd[i]
        for st in range(4):
            c = 0.0 if st == 0 else (1.0 if st == 3 else 0.5)  # RK4 nodes 0, ½, ½, 1
            _accel(pp, ep, t + c * dt, qt, qdt, tau, M, h, L, tx, KV[st])
            for i in range(n):
                KQ[st, i] = qdt[i]
            if st < 3:
                cn = 1.0 if st == 2 else 0.5
                for i in range(n):
                    qt[i] = q[i] + cn * dt * KQ[st, i]
                    qdt[i] = qd[i] + cn * dt * KV[st, i]
        for i in range(n):
            q[i] += dt / 6.0 * (KQ[0, i] + 2.0 * KQ[1, i] + 2.0 * KQ[2, i] + KQ[3, i])
            qd[i] += dt / 6.0 * (KV[0, i] + 2.0 * KV[1, i] + 2.0 * KV[2, i] + KV[3, i])
    return OK, n_steps


# --- binding ---------------------------------------------------------------------


def _bindings(kernels: dict) -> dict:
    """The templates' globals for these kernels (inlined if allocation-free)."""
    return {
        "_fwd": inlined(kernels["fwd"]), "_law": inlined(kernels["law"]),
        "_nominal": inlined(kernels["nominal"]), "_mass_bias": own_nrt(kernels["mass_bias"]),
        "_ref": own_nrt(kernels["ref"]), "_ext": own_nrt(kernels["ext"]),
    }  # fmt: skip


def _jit_loop(run_loop, cache: bool):
    """The loop's numba options, in one place for both ways of binding it."""
    return njit(cache=cache, fastmath=FASTMATH, _nrt=False)(run_loop)


@functools.cache
def loop_for(fwd, law, nominal, mass_bias, ref, ext):
    """The compiled loop for one set of kernels; see the module docstring.

    ``fwd`` is ``DynamicsKernel.forward_dynamics()`` of the plant and
    ``mass_bias`` its ``mass_bias``; ``law`` is ``ControllerKernel.law``;
    ``nominal`` is the nominal model's ``mass_bias``; ``ref`` and ``ext`` are
    the scenario's reference and disturbance. ``fwd``, ``law`` and ``nominal``
    are inlined at numba-IR level into the loop if they are marked
    allocation-free (:mod:`fosmc._inline`: all of fosmc's laws and closed-form
    models are); otherwise they are called. The loop is compiled with the laws'
    fast-math flags (``fosmc.fractional._kernels.FASTMATH``: reassociation and
    contraction, no assumption of finite values, so the divergence checks stay
    exact).

    Why inline: a compiled function called through an argument is not inlined,
    and its arrays are passed as structs at every call. Measured on Case 2 with
    AFoFxNTSM (20 s at dt = control_dt = 1e-4), the loop took 0.29 s with
    everything an argument, 0.23 s with the forward dynamics inlined (the AKB
    model then keeps M and h in registers) and 0.21 s with the law inlined as
    well, and 0.18 s compiled without reference counting (below). The price is
    compile time, about 9 s per set of kernels, which the cache pays once.
    (benchmarks/bench_closed_loop.py gives today's figure.)

    The loop is compiled with ``_nrt=False``: it allocates nothing (the caller
    passes :func:`workspace`), so it needs none of numba's reference counting.
    With it, every array view (``KV[st]``, ``scratch[0]``, ``ops[0]``) and every
    call costs an atomic increment and decrement of the array's meminfo. A
    profile (perf) of the loop put a quarter of its time in
    ``NRT_incref``/``NRT_decref``; numba's pruning pass cannot remove refcount
    pairs split across branches and loops (numba issue #2350, where a maintainer
    shows the same ``_nrt=False`` remedy). Without it the loop went from
    0.21-0.23 to 0.18 s. Everything the loop calls that is not inlined (the
    reference, the disturbance, the URDF tree's ``mass_bias``, a user's law) is
    compiled with reference counting of its own (:func:`fosmc._inline.own_nrt`);
    none of them returns an array, so no ownership crosses the boundary.
    """
    kernels = dict(zip(ROLES, (fwd, law, nominal, mass_bias, ref, ext), strict=True))
    directory = cache_dir()
    if directory is not None and all(map(_is_fosmc_kernel, kernels.values())):
        try:
            return _generated_loop(kernels, directory)
        except OSError:  # an unwritable or full cache folder: compile in this process
            pass
    return _closure_loop(kernels)


def _closure_loop(kernels: dict):
    """The templates bound in a fresh globals dict, compiled for this process only."""
    g = dict(globals())
    g.update(_bindings(kernels))
    g["_accel"] = njit(inline="always")(types.FunctionType(_accel.__code__, g, "_accel"))
    return _jit_loop(types.FunctionType(_run_loop.__code__, g, "run_loop"), cache=False)


def cache_dir() -> Path | None:
    """The folder of the generated loops, or None if caching is off (``FOSMC_CACHE_DIR``)."""
    env = os.environ.get("FOSMC_CACHE_DIR")
    if env is not None and env.strip().lower() in ("", "off", "0", "none"):
        return None
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = Path.home() / ".cache"
        except (RuntimeError, KeyError):  # no home folder: no cache
            return None
    return Path(base) / "fosmc"


def _is_fosmc_kernel(kernel) -> bool:
    """A module-level numba dispatcher of fosmc itself (covered by the source hash)."""
    py = getattr(kernel, "py_func", None)
    if py is None or not py.__module__.startswith("fosmc."):
        return False
    module = sys.modules.get(py.__module__)
    return module is not None and getattr(module, py.__qualname__, None) is kernel


@functools.cache
def _source_hash() -> str:
    """A hash of every fosmc source file: a new one after any edit or upgrade."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _generated_source(kernels: dict) -> str:
    """The module that binds the templates to these kernels, for numba to cache."""
    bound = {"_accel"} | {f"_{r}" for r in ROLES}
    names = sorted(
        n for n in {*_accel.__code__.co_names, *_run_loop.__code__.co_names}
        if n in globals() and n not in bound
    )  # fmt: skip
    lines = [
        '"""Generated by fosmc.sim._loop: one closed loop, cached by numba. Do not edit."""',
        "# ruff: noqa",
        "from numba import njit",
        "from fosmc._inline import inlined, own_nrt",
        f"from fosmc.sim._loop import _jit_loop, {', '.join(names)}",
    ]
    for role, k in kernels.items():
        lines.append(f"from {k.py_func.__module__} import {k.py_func.__qualname__} as _k_{role}")
    for role in ROLES:
        wrap = "inlined" if role in ("fwd", "law", "nominal") else "own_nrt"
        lines.append(f"_{role} = {wrap}(_k_{role})")
    lines += ["", "", inspect.getsource(_accel), "_accel = njit(inline='always')(_accel)", ""]
    lines += ["", inspect.getsource(_run_loop), "run_loop = _jit_loop(_run_loop, cache=True)", ""]
    return "\n".join(lines)


def _generated_loop(kernels: dict, directory: Path):
    """Write (once) and import the generated module of these kernels; its ``run_loop``.

    The modules of one fosmc source live in ``directory/loops-<source hash>``;
    when a new such folder is made, all but the few most recent others (older
    sources, with their numba caches, about 0.7 MB a loop) are removed.
    """
    src = _generated_source(kernels)
    tree = _source_hash()[:16]
    folder = directory / f"loops-{tree}"
    name = f"fosmc_loop_{tree}_{hashlib.sha256(src.encode()).hexdigest()[:16]}"
    path = folder / f"{name}.py"
    if not path.exists():
        if not folder.exists():
            folder.mkdir(parents=True, exist_ok=True)
            _prune(directory, keep=folder)
        tmp = folder / f"{name}.{os.getpid()}.tmp"
        tmp.write_text(src)
        try:  # never overwrite: numba keys its cache on the file's time stamp
            os.link(tmp, path)
        except FileExistsError:
            pass
        finally:
            tmp.unlink()
    if path.read_text() != src:  # not ours (an edit by hand): compile in this process
        return _closure_loop(kernels)
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return module.run_loop


def _prune(directory: Path, keep: Path, most: int = 3) -> None:
    """Remove the ``loops-*`` folders of ``directory`` but ``keep`` and the ``most`` newest."""
    others = sorted(
        (f for f in directory.glob("loops-*") if f.is_dir() and f != keep),
        key=lambda f: f.stat().st_mtime, reverse=True,
    )  # fmt: skip
    for f in others[most:]:
        shutil.rmtree(f, ignore_errors=True)
