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

The cache is only used when it is safe and sound: its folders are created
with mode 0700, and a folder owned by another user, or writable by group or
others, is not loaded from (numba's cache files are pickles); a folder that
cannot be written, a generated module that differs from what fosmc writes,
or a damaged ``.nbi``/``.nbc`` file gives one :class:`LoopCacheWarning` per
process and reason, and the loop is compiled in memory (a damaged index is
emptied, so that the next process writes it afresh).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import os
import shutil
import stat
import sys
import tempfile
import types
import warnings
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


class LoopCacheWarning(UserWarning):
    """The loop cache cannot be used (unsafe, unwritable, damaged): the loop compiles in memory."""


_WARNED: set = set()


def _warn_once(key: object, message: str) -> None:
    """Warn about the cache once per process and reason."""
    if key in _WARNED:
        return
    _WARNED.add(key)
    warnings.warn(message, LoopCacheWarning, stacklevel=3)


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
        except (OSError, RuntimeError) as exc:  # unwritable, full, or no numba cache locator
            _warn_once(("unwritable", str(directory)),
                       f"the loop cache {directory} cannot be used ({_reason(exc)}); the closed "
                       "loop is compiled in memory in every process (set FOSMC_CACHE_DIR to a "
                       "writable folder, or to off)")  # fmt: skip
    return _closure_loop(kernels)


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.strerror}: {exc.filename}" if exc.filename else exc.strerror
    return f"{type(exc).__name__}: {exc}"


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


def unsafe(path: Path) -> str | None:
    """Why the cache folder ``path`` must not be used, or None if it is fine (or absent).

    A folder is refused if it is not a folder, is owned by another user, or
    can be written by its group or by others: numba's cache files are pickles,
    and loading one runs code.
    """
    try:
        st = os.stat(path)  # the target, if path is a symbolic link
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"{path} cannot be examined: {exc.strerror}"
    if not stat.S_ISDIR(st.st_mode):
        return f"{path} is not a folder"
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        return f"{path} is owned by another user (uid {st.st_uid})"
    if st.st_mode & 0o022:
        who = " and ".join(w for w, bit in (("its group", 0o020), ("others", 0o002))
                           if st.st_mode & bit)  # fmt: skip
        return f"{path} is writable by {who} (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _writable(path: Path) -> str | None:
    if not os.access(path, os.W_OK | os.X_OK):
        return f"{path} is not writable"
    return None


def _checked_dir(path: Path) -> str | None:
    """Create ``path`` (mode 0700) if needed; why it cannot be used, or None."""
    if not path.exists():
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    return unsafe(path) or _writable(path)


def _generated_loop(kernels: dict, directory: Path):
    """Write (once) and import the generated module of these kernels; its ``run_loop``.

    The modules of one fosmc source live in ``directory/loops-<source hash>``;
    when a new such folder is made, all but the few most recent others (older
    sources, with their numba caches, about 0.7 MB a loop) are removed. A
    folder that is unsafe (:func:`unsafe`) or not writable is not used: the
    loop is compiled in memory, with one :class:`LoopCacheWarning`.
    """
    src = _generated_source(kernels)
    tree = _source_hash()[:16]
    folder = directory / f"loops-{tree}"
    name = f"fosmc_loop_{tree}_{hashlib.sha256(src.encode()).hexdigest()[:16]}"
    path = folder / f"{name}.py"
    problem = _checked_dir(directory)
    if problem is None:
        new = not folder.exists()
        problem = _checked_dir(folder)
        if problem is None and new:
            _prune(directory, keep=folder)
    if problem is None:
        problem = _checked_dir(folder / "__pycache__")
    if problem is not None:
        _warn_once(("unsafe", problem), f"the loop cache is not used: {problem}; the closed loop "
                   "is compiled in memory (fosmc cache shows the folder)")  # fmt: skip
        return _closure_loop(kernels)
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(src)
            try:  # never overwrite: numba keys its cache on the file's time stamp
                os.link(tmp, path)
            except FileExistsError:
                pass
        finally:
            os.unlink(tmp)
    st = os.lstat(path)
    if stat.S_ISLNK(st.st_mode) or (hasattr(os, "geteuid") and st.st_uid != os.geteuid()):
        msg = (f"the loop cache is not used: {path} is a symbolic link or another user's file; "
               "the closed loop is compiled in memory")  # fmt: skip
        _warn_once(("unsafe", str(path)), msg)
        return _closure_loop(kernels)
    if path.read_text(encoding="utf-8") != src:  # not ours (an edit by hand)
        msg = (f"{path} is not the module fosmc generates (edited?); the closed loop is "
               "compiled in memory (fosmc cache --clear removes it)")  # fmt: skip
        _warn_once(("edited", str(path)), msg)
        return _closure_loop(kernels)
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
    _guard_cache(module.run_loop, folder / "__pycache__")
    return module.run_loop


def _guard_cache(dispatcher, where: Path) -> None:
    """Make a damaged cache entry a miss (with a warning) instead of an error on every call.

    numba loads a cached loop at the first call of each signature; a
    truncated or corrupt ``.nbi`` or ``.nbc`` raises there (and again when it
    saves the new entry). Here such a load warns, empties the index (an
    atomic rewrite) and returns nothing, so that numba compiles the loop and
    writes a fresh entry; a failed save warns and is otherwise ignored.
    """
    cache = getattr(dispatcher, "_cache", None)
    if cache is None or getattr(cache, "_fosmc_guarded", False):
        return
    load, save = cache.load_overload, cache.save_overload

    def safe_load(sig, target_context):
        try:
            return load(sig, target_context)
        except Exception as exc:
            _warn_once(("damaged", str(where)), f"the loop cache in {where} is damaged "
                       f"({type(exc).__name__}: {exc}); the closed loop is compiled again and "
                       "its cache entry rewritten")  # fmt: skip
            try:
                cache.flush()
            except Exception:
                cache.disable()
            return None

    def safe_save(sig, data):
        try:
            save(sig, data)
        except Exception as exc:
            msg = (f"the loop cache in {where} cannot be written ({_reason(exc)}); later "
                   "processes compile the loop again")  # fmt: skip
            _warn_once(("unwritable", str(where)), msg)

    cache.load_overload, cache.save_overload = safe_load, safe_save
    cache._fosmc_guarded = True


def cache_size(directory: Path) -> tuple[int, int]:
    """The number of generated loops in ``directory`` and the bytes of its files.

    Symbolic links are not followed; files that vanish or cannot be read are skipped.
    """
    if not directory.is_dir():
        return 0, 0
    return len(list(directory.glob("loops-*/fosmc_loop_*.py"))), _bytes_under(directory)


def clear_cache(directory: Path) -> tuple[int, int, int, list[str]]:
    """Remove the ``loops-*`` folders of ``directory``.

    Returns
    -------
    folders, loops, size, errors
        What was removed (folders, generated loops and bytes) and one message
        per path that could not be removed. Other files are left alone; a
        symbolic link named ``loops-*`` is removed, not followed.
    """
    folders = loops = size = 0
    errors: list[str] = []
    for sub in sorted(directory.glob("loops-*")):
        if sub.is_symlink() or not sub.is_dir():
            try:
                sub.unlink()
                folders += 1
            except OSError as exc:
                errors.append(f"{sub}: {exc.strerror}")
            continue
        n, b = cache_size_of(sub)
        failed: list[str] = []

        def onexc(func, p, exc, failed=failed):
            exc = exc[1] if isinstance(exc, tuple) else exc  # onerror gives (type, value, tb)
            failed.append(f"{p}: {getattr(exc, 'strerror', None) or exc}")

        if sys.version_info >= (3, 12):
            shutil.rmtree(sub, onexc=onexc)
        else:  # pragma: no cover - Python 3.11
            shutil.rmtree(sub, onerror=onexc)
        if failed or sub.exists():
            errors += failed or [f"{sub}: not removed"]
            continue
        folders, loops, size = folders + 1, loops + n, size + b
    return folders, loops, size, errors


def cache_size_of(folder: Path) -> tuple[int, int]:
    """The generated loops in one ``loops-*`` folder and the bytes of its files."""
    return len(list(folder.glob("fosmc_loop_*.py"))), _bytes_under(folder)


def _bytes_under(folder: Path) -> int:
    size = 0
    for root, _dirs, files in os.walk(folder):  # does not follow links to folders
        for f in files:
            try:
                size += os.lstat(os.path.join(root, f)).st_size
            except OSError:
                pass
    return size


def _prune(directory: Path, keep: Path, most: int = 3) -> None:
    """Remove the ``loops-*`` folders of ``directory`` but ``keep`` and the ``most`` newest."""
    others = sorted(
        (f for f in directory.glob("loops-*") if f.is_dir() and f != keep),
        key=lambda f: f.stat().st_mtime, reverse=True,
    )  # fmt: skip
    for f in others[most:]:
        shutil.rmtree(f, ignore_errors=True)
