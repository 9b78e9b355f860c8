"""``fosmc ros2 demo``: the plant and the controller as two processes over DDS, recorded.

:func:`run_demo` starts ``fosmc ros2 plant`` and ``fosmc ros2 controller`` as
child processes on this host only (:func:`~fosmc.ros2.network.localhost_environment`,
a domain of their own), in lock-step by default, waits until both stop at the
horizon, and returns the controller's record, a :class:`~fosmc.SimulationResult`
that ``fosmc.plots.plot_result`` draws. Ctrl-C stops both children (SIGINT,
then SIGKILL after a grace period); no child outlives the call.
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .network import domain_id_for, localhost_environment

__all__ = ["node_command", "run_demo", "stop"]


def node_command(kind: str, options: dict) -> list[str]:
    """The command line of ``fosmc ros2 KIND`` with ``options`` (name -> value).

    Parameters
    ----------
    kind : {"plant", "controller"}
        Which node.
    options : dict
        Option names without the dashes (``"control_dt"`` for ``--control-dt``) and
        their values; True for a flag; None and False are left out.

    Returns
    -------
    list of str
        The argument vector, starting with this Python.
    """
    argv = [sys.executable, "-m", "fosmc.cli", "ros2", kind]
    for k, v in options.items():
        if v is None or v is False:
            continue
        flag = "--" + k.replace("_", "-")
        if v is True:
            argv.append(flag)
        elif isinstance(v, (list, tuple)):
            argv += [flag, *map(str, v)]
        else:
            argv.append(f"{flag}={v}")
    return argv


def stop(procs: list[subprocess.Popen], grace: float = 20.0) -> None:
    """Stop ``procs``: SIGINT to those still running, SIGKILL to those left after ``grace`` s.

    Parameters
    ----------
    procs : list of Popen
        Child processes.
    grace : float
        Seconds to wait for a clean shutdown.
    """
    for p in procs:
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                p.send_signal(signal.SIGINT)
    end = time.monotonic() + grace
    for p in procs:
        try:
            p.wait(timeout=max(end - time.monotonic(), 0.1))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run_demo(out: str | Path, *, robot: str = "puma560", controller: str = "AFoFxNTSM",
             scenario: str = "default", horizon: float = 1.0, dt: float = 1e-4,
             control_dt: float = 1e-3, limits: float | None = None, mode: str = "lockstep",
             domain_id: int | None = None, timeout: float = 600.0, log=None):  # fmt: skip
    """Run the plant and the controller over DDS and return the controller's record.

    Parameters
    ----------
    out : str or Path
        The ``.npz`` file of the record (a :class:`~fosmc.SimulationResult`).
    robot, controller, scenario : str
        As the nodes' parameters of the same names.
    horizon : float
        s; both nodes stop there.
    dt, control_dt : float
        The plant's step and the control period, s.
    limits : float, optional
        The torque clamp of both, N m.
    mode : {"lockstep", "wall"}
        Lock-step on the plant's simulated time, or the wall clock.
    domain_id : int, optional
        The ROS domain; default one of this process's (:func:`domain_id_for`).
    timeout : float
        s of wall time before the run is given up (both children stopped).
    log : file, optional
        Where the children's output goes (default a temporary file, shown on failure).

    Returns
    -------
    SimulationResult
        The record: one sample per control period.
    """
    from ..sim import load

    if mode not in ("lockstep", "wall"):
        raise ValueError(f"mode must be lockstep or wall, got {mode!r}")
    out = Path(out)
    env = localhost_environment(domain_id_for(0) if domain_id is None else domain_id)
    env["PYTHONUNBUFFERED"] = "1"  # the children's log lines in order
    common = {"robot": robot, "scenario": scenario, "horizon": horizon, "mode": mode,
              "limits": limits}  # fmt: skip
    plant = node_command("plant", {**common, "dt": dt, "control_dt": control_dt})
    ctrl = node_command("controller", {**common, "controller": controller,
                                       "rate": 1.0 / control_dt, "record": out,
                                       "stop_at_horizon": True})  # fmt: skip
    own = log is None
    log = tempfile.TemporaryFile("w+") if own else log
    procs: list[subprocess.Popen] = []
    try:
        for argv in (ctrl, plant):
            procs.append(subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                          stderr=subprocess.STDOUT))  # fmt: skip
        end = time.monotonic() + timeout
        while any(p.poll() is None for p in procs) and time.monotonic() < end:
            time.sleep(0.05)
            if any(p.poll() not in (None, 0) for p in procs):
                break
        codes = [p.poll() for p in procs]
        if codes != [0, 0]:
            stop(procs)
            log.seek(0)
            tail = log.read()[-2000:] if own else ""
            what = "timed out" if None in codes else f"failed (exit codes {codes})"
            raise RuntimeError(f"the ROS 2 demo {what}; its output ends:\n{tail}")
    finally:
        stop(procs)
        if own:
            log.close()
    return load(out)
