"""The controller node on the wall clock at 1 kHz, over real DDS on the loopback (not a test).

For each rclpy executor (SingleThreadedExecutor, and the events executor if
this rclpy has one), ``fosmc ros2 plant --mode wall`` and ``fosmc ros2
controller --mode wall`` run as two processes in a domain of their own
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, ``ROS_LOCALHOST_ONLY=1``);
after the loop has closed and a second of warm-up, the controller's timing
record over ``--duration`` s gives:

- the achieved rate (control periods per second);
- the latency from a joint state's stamp (the plant's clock when it published)
  to the command's publication, p50/p99/max;
- the period jitter, |Δt − T| between successive timer callbacks, p50/p99/max;
- deadline misses: periods of the 1 kHz grid in which no command was published.

    python benchmarks/bench_ros2.py             # 60 s per executor
    python benchmarks/bench_ros2.py --quick     # 3 s per executor (CI: that it runs)
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fosmc.ros2.demo import node_command, stop
from fosmc.ros2.network import domain_id_for, localhost_environment


def _wait_for(path: Path, text: str, procs, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in path.read_text():
            return
        if any(p.poll() is not None for p in procs):
            break
        time.sleep(0.05)
    raise RuntimeError(f"{text!r} not seen; the controller's output:\n{path.read_text()}")


def run(executor: str, duration: float, rate: float, domain: int, folder: Path) -> dict:
    """One closed loop on the wall clock; the statistics of its controller's periods."""
    env = localhost_environment(domain)
    env.update(ROS_LOG_DIR=str(folder / "ros-log"), PYTHONUNBUFFERED="1")
    timing, log = folder / f"timing-{executor}.npz", folder / f"controller-{executor}.log"
    common = {"mode": "wall", "limits": 50.0, "horizon": duration + 600.0}
    ctrl = node_command("controller", {**common, "executor": executor, "rate": rate,
                                       "timing_record": timing})  # fmt: skip
    plant = node_command("plant", {**common, "control_dt": 1.0 / rate, "dt": 1e-4})
    procs = []
    with open(log, "w") as out, open(folder / f"plant-{executor}.log", "w") as pout:
        try:
            for argv, f in ((ctrl, out), (plant, pout)):
                procs.append(subprocess.Popen(argv, env=env, stdout=f, stdin=subprocess.DEVNULL,
                                              stderr=subprocess.STDOUT))  # fmt: skip
            _wait_for(log, "control resumes", procs, 300.0)
            time.sleep(1.0 + duration + 0.5)
            procs[0].send_signal(signal.SIGINT)
            procs[0].wait(timeout=60)
        finally:
            stop(procs)
    t = np.load(timing)["timing"].astype(np.int64)  # start, stamp, publication (ns)
    t0 = t[0, 0] + 1_000_000_000  # after a second of warm-up
    w = t[(t[:, 0] >= t0) & (t[:, 0] < t0 + round(duration * 1e9))]
    period = round(1e9 / rate)
    slots = round(duration * 1e9) // period
    filled = np.unique((w[:, 2] - t0) // period)
    filled = filled[(filled >= 0) & (filled < slots)]
    lat = (w[:, 2] - w[:, 1]) / 1e3  # µs
    jit = np.abs(np.diff(w[:, 0]) - period) / 1e3
    q = lambda a: (np.percentile(a, 50), np.percentile(a, 99), a.max())  # noqa: E731
    return {"executor": executor, "rate": len(w) / duration, "latency": q(lat),
            "jitter": q(jit), "misses": int(slots - filled.size), "slots": int(slots)}  # fmt: skip


def main() -> int:
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # started as a background job:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # the nodes get Ctrl-C back
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 s per executor")
    ap.add_argument("--duration", type=float, default=60.0, help="s per executor (default 60)")
    ap.add_argument("--rate", type=float, default=1000.0, help="Hz (default 1000)")
    args = ap.parse_args()
    duration = 3.0 if args.quick else args.duration
    from fosmc.ros2._ros import ros

    executors = ["single"] + (["events"] if ros().EventsExecutor is not None else [])
    print(f"fosmc ros2 controller (AFoFxNTSM, AKB PUMA 560) at {args.rate:g} Hz on the wall "
          f"clock against fosmc ros2 plant, {duration:g} s per executor, DDS on the loopback "
          f"({os.cpu_count()} cores)\n")  # fmt: skip
    print("| executor | rate (Hz) | latency p50 / p99 / max (µs) | jitter p50 / p99 / max (µs) "
          "| missed periods |")  # fmt: skip
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for i, name in enumerate(executors):
            s = run(name, duration, args.rate, domain_id_for(50 + i), Path(tmp))
            lat = " / ".join(f"{v:.0f}" for v in s["latency"])
            jit = " / ".join(f"{v:.0f}" for v in s["jitter"])
            print(f"| {name} | {s['rate']:.0f} | {lat} | {jit} | {s['misses']} of "
                  f"{s['slots']} |", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
