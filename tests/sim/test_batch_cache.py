"""The batch loop's disk cache: written once, loaded by a later process, same numbers as in memory.

Slow: each test compiles the batch loop afresh (20-40 s on 2 shared cores).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from fosmc import Drive, control, robots, scenarios
from fosmc.sim import _batch_bind
from fosmc.sim.batch import simulate_batch

CHILD = """
import json
from fosmc import control, robots, scenarios
from fosmc.sim._batch_bind import BatchLayout, batch_loop_for
from fosmc.sim.batch import simulate_batch
c, r, sc = control.AFoFxNTSM.paper(), robots.Puma560(), scenarios.paper_case(2, 0.05)
res = simulate_batch(r, [c, c.replace(alpha=0.8)], sc, t_w=0.02, engine="runs")
k, ck = r.kernel(), c.lower(3, 1e-3, 0.05)
run = batch_loop_for(k.forward_dynamics(), ck.law, k.mass_bias, k.mass_bias, sc.reference,
                     sc.external, BatchLayout(type(ck.gains), (1, 1, 1), (1, 1, 1)))
print(json.dumps({"hits": sum(run.stats.cache_hits.values()),
                  "module": run.py_func.__module__, "q": res.q.tolist()}))
"""


def _child(folder):
    env = {**os.environ, "FOSMC_CACHE_DIR": str(folder)}
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_loads_the_batch_loop_from_the_cache(tmp_path):
    first = _child(tmp_path)
    second = _child(tmp_path)
    assert first["module"].startswith("fosmc_batch_")
    assert first["hits"] == 0
    assert second["hits"] >= 1
    assert second["q"] == first["q"]
    assert len(list(tmp_path.glob("loops-*/fosmc_batch_*.py"))) == 1


@pytest.mark.slow
def test_generated_and_in_memory_batch_loops_agree_to_the_bit(monkeypatch):
    robot, c, sc = robots.Puma560(), control.AFoFxNTSM.paper(), scenarios.paper_case(2, 0.1)
    ctrls = [c, c.replace(alpha=0.8), c.replace(delta4=30.0)]
    drives = [Drive(), Drive(noise=(1e-4, 1e-3), seed=5), Drive(delay=1)]
    cached = simulate_batch(robot, ctrls, sc, drives=drives, t_w=0.05, engine="runs")
    monkeypatch.setenv("FOSMC_CACHE_DIR", "off")
    fresh_bind = _batch_bind.batch_loop_for.__wrapped__
    monkeypatch.setattr("fosmc.sim.batch.batch_loop_for", fresh_bind)
    fresh = simulate_batch(robot, ctrls, sc, drives=drives, t_w=0.05, engine="runs")
    np.testing.assert_array_equal(fresh.q, cached.q)
    np.testing.assert_array_equal(fresh.rms, cached.rms)
    np.testing.assert_array_equal(fresh.chattering, cached.chattering)
