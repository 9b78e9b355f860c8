"""Are the paper's runs bit-identical to those of another revision? (the guard of a refactor)

Run:  python tools/compare_runs.py REV [--horizon T]

Runs AFoFxNTSM, ATDENTSM and SMC on Case 2 and FoFxNTSM on Case 1 (dt 1e-4,
control_dt 1e-3, 20 s by default) in this checkout and in git revision REV
(extracted with ``git archive``, each in a fresh process with its own loop
cache), and prints, per run, a SHA-256 of the bytes of q and τ and the steady
RMS; it exits with 1 if any run differs.

The hashes belong to this machine: the loop is compiled for the host CPU with
fast-math contraction, so another CPU changes the last bits (compiled for a
plain x86-64 target, all four hashes change). Both revisions run here, so the
comparison holds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

RUNS = """
import hashlib, json, numpy as np, fosmc
from fosmc import control, robots, scenarios
out = {}
for name, case in [("AFoFxNTSM", 2), ("ATDENTSM", 2), ("FoFxNTSM", 1), ("SMC", 2)]:
    r = fosmc.simulate(robots.Puma560(), getattr(control, name).paper(),
                       scenarios.paper_case(case, HORIZON), dt=1e-4, control_dt=1e-3)
    h = hashlib.sha256(np.concatenate([r.q.ravel(), r.tau.ravel()]).tobytes()).hexdigest()
    rms = float(np.sqrt(np.mean(r.error[r.time >= 1.0] ** 2)))
    out[f"case {case} {name}"] = [h[:16], rms]
print(json.dumps(out))
"""


def _runs(src: str, cache: str, horizon: float) -> dict:
    env = {**os.environ, "PYTHONPATH": src, "FOSMC_CACHE_DIR": cache}
    code = RUNS.replace("HORIZON", repr(horizon))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def _failed(what: str, exc: subprocess.CalledProcessError) -> SystemExit:
    """One line on stderr (the failed command's last line of stderr), and exit status 2."""
    err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else exc.stderr
    last = (err or "").strip().splitlines()[-1:] or [f"exit status {exc.returncode}"]
    print(f"compare_runs: {what}: {last[0]}", file=sys.stderr)
    return SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    """Print the comparison; return 1 if a run differs (exit 2 if a revision cannot run)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="the git revision to compare with")
    ap.add_argument("--horizon", type=float, default=20.0, help="s (default 20)")
    args = ap.parse_args(argv)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory() as tmp:
        try:
            archive = subprocess.run(["git", "-C", here, "archive", args.rev],
                                     capture_output=True, check=True).stdout  # fmt: skip
        except subprocess.CalledProcessError as exc:
            raise _failed(f"no git revision {args.rev!r} to compare with", exc) from None
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        runs = {}
        for side, src in (("this checkout", os.path.join(here, "src")),
                          (args.rev, os.path.join(tmp, "src"))):  # fmt: skip
            try:
                runs[side] = _runs(src, os.path.join(tmp, f"cache-{len(runs)}"), args.horizon)
            except subprocess.CalledProcessError as exc:
                raise _failed(f"the runs of {side} failed", exc) from None
        new, old = runs["this checkout"], runs[args.rev]
    print(f"| run | this checkout | {args.rev} | steady RMS (rad) | same |")
    print("|---|---|---|---|---|")
    same = True
    for key, (h, rms) in new.items():
        h0, rms0 = old.get(key, ["(none)", float("nan")])
        same &= h == h0
        print(f"| {key} | {h} | {h0} | {rms:.6g} / {rms0:.6g} | {'yes' if h == h0 else 'NO'} |")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
