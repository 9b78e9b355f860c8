"""The C anchor: fosmc's Case 2 loop against a hand-written C loop of the same run.

Run:  python benchmarks/bench_c_anchor.py [--quick] [--rounds R] [--repeat N] [--batch B]

``c_anchor/anchor.c`` is the whole closed loop in plain C: the AKB PUMA 560 (its
Coriolis terms derived by hand from M, not fosmc's generated ones), the
AFoFxNTSM law (eqs. 9, 32-34), its three SOE fractional operators (every
recurrence coefficient computed in C from the SOE kernel's poles and weights),
the Case 2 reference and τ_f + τ_d, and the RK4 loop of
``fosmc.sim._template``. Python passes it only numbers: the robot's constants,
the gains, the scenario's parameters and the SOE kernels.

The script builds it with the system C compiler (``cc -O3 -march=native
-shared -fPIC``) into a temporary folder, three ways:

- ``strict``: no fast-math (GCC's default ``-ffp-contract=fast`` still fuses
  multiply-adds);
- ``numba``: the flags fosmc compiles with (``fosmc.fractional.compiled.FASTMATH``:
  reassociation, contraction, no signed zeros), as ``-fassociative-math
  -fno-signed-zeros -fno-trapping-math -ffp-contract=fast``;
- ``fast-math``: ``-ffast-math`` (its finite-math assumption cannot remove the
  divergence test: that reads the bits).

Each is checked against ``fosmc.simulate`` of the same run (see :func:`compare`
for the bound and why), then timed with fosmc's loop in alternating rounds,
best of ``--repeat`` per round: the ratio fosmc / C is the figure. Both the
wall time and the CPU time of this process are taken; the ratio of CPU times
is the steadier one on a shared machine (a process waiting for a core does
not count; /proc/self/schedstat showed fosmc's 20 s run waiting 0.05-0.1 s
for a core, in a 0.23-0.33 s wall time, under a load of 3 on 2 cores). The C
time includes allocating the output arrays, as ``fosmc.simulate``'s does;
neither includes compiling. A batched fosmc loop (``fosmc.simulate_batch``,
or ``fosmc.sim.batch.simulate_batch`` while it is not exported) is timed in
the same rounds when it exists, B copies of the run a call (``--batch``,
default 64): run-steps per CPU-second, and per core of wall time; it is
skipped with a message when it does not. With no C compiler the script says
so and exits 0; it exits 1 if a C build is outside the bound.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

import fosmc
from fosmc import control, robots, scenarios
from fosmc.fractional.soe import soe_kernel

SOURCE = Path(__file__).resolve().parent / "c_anchor" / "anchor.c"

# The gains in the order of the enum G_* of anchor.c, read by name from the lowered gains.
GAIN_NAMES = ("delta1", "delta2", "delta3", "delta4", "delta5", "delta6", "beta1", "beta2",
              "zeta1", "zeta2", "gamma1", "gamma2", "gamma3", "omega", "guard",
              "control_dt")  # fmt: skip

BASE = ("-O3", "-march=native", "-shared", "-fPIC")
FLAGS = {
    "strict": (),
    "numba": (
        "-fassociative-math",
        "-fno-signed-zeros",
        "-fno-trapping-math",
        "-ffp-contract=fast",
    ),
    "fast-math": ("-ffast-math",),
}
STATUS = {0: "OK", 1: "NONFINITE", 2: "Q_BOUND", 3: "TAU_BOUND", 10: "SINGULAR", 11: "BAD_P"}

# The bound of :func:`compare` (see its docstring), about 1000 times the measured difference.
Q_TOL = 1e-12  # max |Δq|, rad
TAU_TOL = 1e-10  # max |Δτ| / max |τ|
ADAPT_TOL = 1e-12  # max |Δl̂| / max |l̂|


def compiler() -> str | None:
    """The system C compiler (``cc``, else ``gcc``, else ``clang``) or None.

    Returns
    -------
    str or None
        Its path.
    """
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def build(cc: str, folder: str, variant: str = "strict") -> ctypes.CDLL:
    """Compile ``anchor.c`` with ``cc -O3 -march=native`` and the ``variant``'s flags; load it.

    Parameters
    ----------
    cc : str
        The compiler.
    folder : str
        Where the shared library is written.
    variant : str
        A key of :data:`FLAGS`.

    Returns
    -------
    ctypes.CDLL
        The library, ``anchor_run`` typed.
    """
    out = os.path.join(folder, f"anchor-{variant}.so")
    cmd = [cc, *BASE, *FLAGS[variant], "-o", out, str(SOURCE), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(out)
    dp, lp = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_long)
    d, ll = ctypes.c_double, ctypes.c_long
    lib.anchor_run.restype = ctypes.c_int
    lib.anchor_run.argtypes = [dp, dp, dp, dp, dp, dp, d, ll, ll, dp, d, d, dp, dp, lp, dp, dp,
                               dp, dp, dp, dp, dp, dp, dp, dp, lp]  # fmt: skip
    return lib


class Inputs(NamedTuple):
    """What the C loop is given: numbers only (see ``anchor_run`` in anchor.c)."""

    plant: np.ndarray
    nominal: np.ndarray
    ref: np.ndarray
    ext: np.ndarray
    q0: np.ndarray
    qd0: np.ndarray
    dt: float
    ratio: int
    n_steps: int
    tau_max: np.ndarray
    q_bound: float
    tau_bound: float
    gains: np.ndarray
    orders: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    weights: np.ndarray
    l0: np.ndarray


def inputs(horizon: float = 20.0, dt: float = 1e-4, control_dt: float = 1e-4) -> Inputs:
    """The numbers of the Case 2 run: AKB PUMA, ``AFoFxNTSM.paper()``, ``paper_case(2)``.

    The SOE kernels are fitted here with fosmc's ``soe_kernel``, with the
    arguments the controller's lowering uses (checked: same P as the lowered
    operators); the C builds every recurrence coefficient from them.

    Parameters
    ----------
    horizon, dt, control_dt : float
        The run, s.

    Returns
    -------
    Inputs
    """
    robot = robots.Puma560()
    ctrl = control.AFoFxNTSM.paper()
    sc = scenarios.paper_case(2, horizon)
    ck = ctrl.lower(3, control_dt, horizon)
    gains = np.array([float(getattr(ck.gains, k)) for k in GAIN_NAMES])
    orders = np.array([ctrl.alpha - 1.0, ctrl.alpha, ctrl.alpha1])
    if ctrl.first_sample != "point" or ctrl.fractional_method != "soe":
        raise ValueError("the anchor implements the SOE operators with first_sample='point'")
    kernels = []
    for order, coef in zip(orders, ck.ops.const, strict=True):
        beta = order if order > 0 else 1.0 + order  # t^-β: D^a has β = a, I^μ has β = 1 - μ
        ker = soe_kernel(beta, control_dt, max(horizon, control_dt), ctrl.tol)
        if ker.n_terms != int(coef[1]):
            raise RuntimeError(f"SOE kernel of order {order}: {ker.n_terms} terms here, "
                               f"{int(coef[1])} in the lowered controller")  # fmt: skip
        kernels.append(ker)
    n_steps = round(horizon / dt)
    ratio = round(control_dt / dt)
    p = robot.kernel().params
    return Inputs(
        p.copy(), p.copy(), sc.reference_params.copy(), sc.external_params.copy(),
        sc.q0.copy(), sc.qd0.copy(), dt, ratio, n_steps, np.full(3, np.inf), 10.0, 1e6,
        gains, orders, np.array([k.n_terms for k in kernels], dtype=np.int64),
        np.concatenate([k.exponents for k in kernels]),
        np.concatenate([k.weights for k in kernels]), np.array(ctrl.l_hat0, dtype=float),
    )  # fmt: skip


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def run_c(lib: ctypes.CDLL, x: Inputs) -> dict[str, np.ndarray]:
    """One run of the C loop; its outputs allocated here (as ``fosmc.simulate`` does).

    Parameters
    ----------
    lib : ctypes.CDLL
        From :func:`build`.
    x : Inputs
        From :func:`inputs`.

    Returns
    -------
    dict
        ``t`` (N,), ``q``, ``qd``, ``q_ref``, ``tau``, ``s``, ``adapt`` (N, 3).

    Raises
    ------
    RuntimeError
        If the C loop does not end with status OK.
    """
    N = x.n_steps + 1
    T = np.empty(N)
    Q, QD, QR, TAU, S, A = (np.empty((N, 3)) for _ in range(6))
    k = ctypes.c_long(0)
    P = np.ascontiguousarray(x.P, dtype=np.int64)
    status = lib.anchor_run(
        _ptr(x.plant), _ptr(x.nominal), _ptr(x.ref), _ptr(x.ext), _ptr(x.q0), _ptr(x.qd0),
        x.dt, x.ratio, x.n_steps, _ptr(x.tau_max), x.q_bound, x.tau_bound, _ptr(x.gains),
        _ptr(x.orders), P.ctypes.data_as(ctypes.POINTER(ctypes.c_long)), _ptr(x.poles),
        _ptr(x.weights), _ptr(x.l0), _ptr(T), _ptr(Q), _ptr(QD), _ptr(QR), _ptr(TAU), _ptr(S),
        _ptr(A), ctypes.byref(k),
    )  # fmt: skip
    if status != 0:
        raise RuntimeError(f"C loop: status {STATUS.get(status, status)} at step {k.value}")
    return {"t": T, "q": Q, "qd": QD, "q_ref": QR, "tau": TAU, "s": S, "adapt": A}


def run_fosmc(horizon: float = 20.0, dt: float = 1e-4, control_dt: float = 1e-4):
    """``fosmc.simulate`` of the same run.

    Parameters
    ----------
    horizon, dt, control_dt : float
        The run, s.

    Returns
    -------
    SimulationResult
    """
    sc = scenarios.paper_case(2, horizon)
    return fosmc.simulate(
        robots.Puma560(), control.AFoFxNTSM.paper(), sc, dt=dt, control_dt=control_dt
    )


class Difference(NamedTuple):
    """How far the C run is from fosmc's, each the largest over the run; see :func:`compare`."""

    q: float  # |Δq|, rad
    qd: float  # |Δq̇|, rad/s
    tau: float  # |Δτ| / max |τ|
    s: float  # |Δs| / max |s|
    adapt: float  # |Δl̂| / max |l̂|

    def within(self) -> bool:
        """Whether the difference is within the stated bound.

        Returns
        -------
        bool
        """
        return self.q <= Q_TOL and self.tau <= TAU_TOL and self.adapt <= ADAPT_TOL


def compare(res, c: dict[str, np.ndarray]) -> Difference:
    """The C run against ``fosmc.simulate``'s, sample by sample.

    The bound: |Δq| <= 1e-12 rad (:data:`Q_TOL`), |Δτ| <= 1e-10 of the run's
    peak |τ| (:data:`TAU_TOL`) and |Δl̂| <= 1e-12 of l̂'s scale
    (:data:`ADAPT_TOL`), at every sample. Why not bit for bit: the two are
    compiled apart (numba/LLVM with fast-math reassociation and contraction,
    ``fosmc.fractional.compiled.FASTMATH``; GCC, with or without it), with
    different libm calls (glibc's exp, log, sin, cos, tgamma against
    LLVM's/NumPy's/SciPy's), the SOE recurrence coefficients computed apart
    (C against ``fosmc.fractional._plans``) and a different but equal
    expression of the Coriolis terms, so every tick differs in its last bits
    (~1e-16 relative). Measured on the 20 s run: |Δq| <= 7e-16 rad and
    |Δτ| <= 1.3e-13 of the peak for every build (benchmarks/README.md): the
    loop contracts, so rounding does not grow. The margin of 1000 is for
    another machine's rounding; one thing would break it: the law switches on
    sign(s), so a rounding that flipped sign(s) at one tick would move τ
    there by M̂ times twice the switching terms (the bound l̂1 + l̂2‖q‖ +
    l̂3‖q̇‖² ≈ 0.04 and δ6 c0 ≈ 0.026 rad/s², c0 the first weight of D^α1):
    0.2-0.9 N m, 2e-4 of the peak (4757 N m at the start). That needs |s| within rounding
    of 0 at a tick; in this run |s| chatters at about 1e-2 (its median after
    2 s), and no tick flips. A wrong term anywhere moves q by far more than
    the bound (tests/test_c_anchor.py changes one inertia constant, a gain or
    an SOE kernel by 1e-8 relative and sees each).

    Parameters
    ----------
    res : SimulationResult
        fosmc's run.
    c : dict
        :func:`run_c`'s.

    Returns
    -------
    Difference
    """
    if not np.array_equal(res.time, c["t"]):
        raise AssertionError("the two runs have different time grids")

    def rel(a, b):
        return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(a))), 1e-300))

    return Difference(
        float(np.max(np.abs(res.q - c["q"]))), float(np.max(np.abs(res.qd - c["qd"]))),
        rel(res.tau, c["tau"]), rel(res.s, c["s"]), rel(res.adaptive, c["adapt"]),
    )  # fmt: skip


def batch_function():
    """``fosmc.simulate_batch`` (or ``fosmc.sim.batch.simulate_batch``) if this checkout has it.

    Returns
    -------
    callable or None
    """
    fn = getattr(fosmc, "simulate_batch", None)
    if fn is None:
        try:
            from fosmc.sim.batch import simulate_batch as fn
        except ImportError:
            return None
    return fn


def _batch_hook(horizon: float, dt: float, control_dt: float, B: int):
    """(a call of the batched loop on B copies of the run, None), or (None, why not).

    The batched loop of issue #23 item 1, ``simulate_batch(robot, controllers,
    scenarios, *, dt, control_dt)``, one shared controller and B scenarios. It
    is probed on two runs of up to 2 s first (compiling it); a missing function or another signature
    is a skip, with the reason, never an error of this benchmark.
    """
    fn = batch_function()
    if fn is None:
        return None, "no fosmc.simulate_batch in this checkout"
    robot, ctrl = robots.Puma560(), control.AFoFxNTSM.paper()
    sc = scenarios.paper_case(2, horizon)
    kw = {"dt": dt, "control_dt": control_dt}
    try:
        fn(robot, ctrl, [sc.replace(horizon=min(horizon, 2.0))] * 2, **kw)  # compiles
    except Exception as err:  # being written elsewhere: any failure is a skip
        return None, f"simulate_batch(robot, controller, [scenarios], dt=, control_dt=): {err!r}"
    return (lambda: fn(robot, ctrl, [sc] * B, **kw)), None


def _threads() -> int:
    """The threads numba may run a batch on (its per-core rate divides by them)."""
    import numba

    return max(1, int(numba.get_num_threads()))


def timed(f) -> tuple[float, float]:
    """Wall and CPU seconds of one call of ``f`` (CPU: every thread of this process).

    On the shared machine the CPU time is the steadier figure (time another
    process takes is not counted), and for a threaded batch it is the
    core-seconds the batch used.

    Returns
    -------
    tuple of float
        (wall, CPU) seconds.
    """
    w0, c0 = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - w0, time.process_time() - c0


def main() -> int:
    """Check and time; print markdown.

    Returns
    -------
    int
        The exit status: 0, or 1 if a C build is outside the bound of :func:`compare`.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 2 s run, 2 rounds of 2")
    ap.add_argument("--rounds", type=int, default=None, help="alternating rounds (default 5)")
    ap.add_argument("--repeat", type=int, default=None, help="best of N per round (default 3)")
    ap.add_argument("--batch", type=int, default=64, help="runs per simulate_batch call")
    args = ap.parse_args()
    horizon = 2.0 if args.quick else 20.0
    rounds = args.rounds or (2 if args.quick else 5)
    repeat = args.repeat or (2 if args.quick else 3)
    dt = control_dt = 1e-4
    cc = compiler()
    if cc is None:
        print("no C compiler found (cc, gcc, clang): the C anchor is skipped")
        return 0
    x = inputs(horizon, dt, control_dt)
    res = run_fosmc(horizon, dt, control_dt)  # compiles or loads fosmc's loop
    print(f"\n### C anchor: Case 2, AFoFxNTSM, AKB PUMA, {horizon:g} s at dt = control_dt = "
          f"{dt:g} ({x.n_steps} RK4 steps)\n")  # fmt: skip
    print(f"compiler: {cc} ({_version(cc)}); base flags: {' '.join(BASE)}\n")
    print(
        f"Bound: max |dq| <= {Q_TOL:g} rad, max |dtau| <= {TAU_TOL:g} max |tau|, "
        f"max |dl| <= {ADAPT_TOL:g} max |l| (see compare()).\n"
    )
    print(
        "| C build | max abs dq (rad) | max abs dqd (rad/s) | max dtau / max tau "
        "| max ds / max s | max dl / max l | within bound |"
    )
    print("|---|---|---|---|---|---|---|")
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        libs = {}
        for variant in FLAGS:
            libs[variant] = build(cc, tmp, variant)
            d = compare(res, run_c(libs[variant], x))
            ok = d.within()
            status |= not ok
            print(
                f"| {variant} | {d.q:.1e} | {d.qd:.1e} | {d.tau:.1e} | {d.s:.1e} "
                f"| {d.adapt:.1e} | {'yes' if ok else 'NO'} |"
            )
        fns = {"fosmc.simulate": lambda: run_fosmc(horizon, dt, control_dt)}
        for variant, lib in libs.items():
            fns[f"C, {variant}"] = lambda lib=lib: run_c(lib, x)
        batch, why = _batch_hook(horizon, dt, control_dt, args.batch)
        if batch is not None:
            fns[f"fosmc.simulate_batch, B = {args.batch}"] = batch
        # runs per call, and the cores a call may use (numba's threads for a batch)
        n_runs = {k: (args.batch if k.startswith("fosmc.simulate_batch") else 1) for k in fns}
        cores = {k: (_threads() if k.startswith("fosmc.simulate_batch") else 1) for k in fns}
        wall: dict[str, list[float]] = {k: [] for k in fns}
        cpu: dict[str, list[float]] = {k: [] for k in fns}
        for _ in range(rounds):
            for name, f in fns.items():
                ts = [timed(f) for _ in range(repeat if n_runs[name] == 1 else 1)]
                wall[name].append(min(t[0] for t in ts))
                cpu[name].append(min(t[1] for t in ts))
        short = x._replace(n_steps=10)
        fixed = {"fosmc.simulate": lambda: run_fosmc(10 * dt, dt, control_dt),
                 "C, numba": lambda: run_c(libs["numba"], short)}  # fmt: skip
        fixed = {k: min(timed(f)[0] for _ in range(20)) for k, f in fixed.items()}
    print(
        f"\nTimes: best of {repeat} per round (a batch: 1), {rounds} alternating rounds; the "
        "C includes allocating its outputs, neither includes compiling. Ratios are per "
        "run-step: of CPU time, and of wall time per core.\n"
    )
    print("| loop | runs a call | best wall (s) | median wall (s) | worst / best round "
          "| best CPU (s) | run-steps per CPU-second | fosmc.simulate / this, CPU "
          "| fosmc.simulate / this, wall per core |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    ref_w, ref_c = min(wall["fosmc.simulate"]), min(cpu["fosmc.simulate"])
    for name in fns:
        bw, bc, per = min(wall[name]), min(cpu[name]), n_runs[name] * x.n_steps
        print(f"| {name} | {n_runs[name]} | {bw:.4f} | {float(np.median(wall[name])):.4f} "
              f"| {max(wall[name]) / bw:.2f} | {bc:.4f} | {per / bc:.3g} "
              f"| {ref_c * n_runs[name] / bc:.2f} "
              f"| {ref_w * n_runs[name] / (bw * cores[name]):.2f} |")  # fmt: skip
    per_round = {k: np.array(cpu["fosmc.simulate"]) * n_runs[k] / np.array(cpu[k]) for k in fns}
    spread = ", ".join(f"{k} {r.min():.2f}-{r.max():.2f}" for k, r in per_round.items()
                       if k != "fosmc.simulate")  # fmt: skip
    print(f"\nfosmc.simulate / this, CPU, round by round (lowest-highest): {spread}.")
    ms = {k: 1e3 * v for k, v in fixed.items()}
    print(f"\nCost of a call outside the loop (a 10-step run, best of 20): fosmc.simulate "
          f"{ms['fosmc.simulate']:.2f} ms, C {ms['C, numba']:.3f} ms.")  # fmt: skip
    if batch is None:
        print(f"\nbatched loop: skipped ({why})")
    return status


def _version(cc: str) -> str:
    out = subprocess.run([cc, "--version"], capture_output=True, text=True)
    return out.stdout.splitlines()[0] if out.stdout else "unknown version"


if __name__ == "__main__":
    sys.exit(main())
