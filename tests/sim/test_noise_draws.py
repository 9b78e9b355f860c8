"""The drive's normal draws (fosmc.sim.normal): numba's stream, whatever a process compiled first.

Numba compiles the pair of its ``np.random.standard_normal`` once per process,
with the fast-math flags of the first function that draws, and links it into
every later caller. Before fosmc drew its own, a loop compiled in a process
that had drawn from an unflagged function first rounded its noise differently
(one CI run: the realism page's peak torque 164 N m became 167). The second
test fails on that code: its two processes' runs differ.
"""

import json
import os
import subprocess
import sys

import numpy as np
from numba import njit

from fosmc.sim.normal import NO_SPARE, standard_normal


@njit
def _numbas(seed, n):
    np.random.seed(seed)  # noqa: NPY002 - numba's generator
    return np.array([np.random.standard_normal() for _ in range(n)])  # noqa: NPY002


@njit
def _ours(seed, n):
    np.random.seed(seed)  # noqa: NPY002
    has, spare = NO_SPARE
    out = np.empty(n)
    for i in range(n):
        out[i], has, spare = standard_normal(has, spare)
    return out


def test_the_draws_are_numbas_stream_to_its_last_bits():
    ours, numbas = _ours(7, 20_001), _numbas(7, 20_001)  # an odd count: the spare is used
    # the same polar method on the same uniforms, compiled with other flags: a fused
    # x1*x1 + x2*x2 rounds r2 once where numba's may round twice, and log(r2) carries that
    # ulp to 1e-13 relative where r2 is near 1 (z near 0): measured 3.5e-15 absolute at most
    np.testing.assert_allclose(ours, numbas, rtol=1e-14, atol=1e-13)
    assert np.mean(ours == numbas) > 0.5  # most draws agree to the bit
    assert abs(ours.mean()) < 4 / np.sqrt(ours.size) and abs(ours.std() - 1.0) < 0.02
    # the spare of the last pair goes first after a draw, and a seed clears it
    z, has, spare = standard_normal(True, 0.25)
    assert (z, has, spare) == (0.25, False, 0.0)


RUN = """
import hashlib, json, sys
import numpy as np
from numba import njit
if sys.argv[1] == "unflagged-first":
    @njit
    def first(seed, out):
        np.random.seed(seed)
        for i in range(out.size):
            out[i] = np.random.standard_normal()  # numba's pair, compiled without fast-math
        return 0
    first(1, np.empty(3))
from fosmc.experiments.realism import conditions, controllers, runner
cond = conditions.condition("realistic_blended")  # noise, encoders, delay, model error
entry = {e.key: e for e in controllers.entries()}["case2/AFoFxNTSM/paper"]
spec = runner.RunSpec(0, cond.key, entry.key, 0, 12345)
row = runner.run_one(spec, entry, cond, horizon=1.0, dt=1e-4, t_w=0.5)
print(json.dumps(row, sort_keys=True, default=str))
"""


def test_a_noisy_run_does_not_depend_on_what_its_process_compiled_first(tmp_path):
    procs = []
    for how in ("plain", "unflagged-first"):
        env = {**os.environ, "FOSMC_CACHE_DIR": str(tmp_path / how)}  # each compiles its loop
        procs.append(subprocess.Popen([sys.executable, "-c", RUN, how], env=env, text=True,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE))  # fmt: skip
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
    plain, other = (json.loads(out) for out, _ in outs)
    assert plain["status"] == "ok" and plain["rms_whole"] > 0
    # one platform, one source, one compiler: the bits are equal (a rounding bound would hide
    # exactly the difference this test is for; across platforms no test compares bits)
    assert other == plain
