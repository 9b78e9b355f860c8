"""The closed loop's disk cache: generated once, loaded by later processes, never stale."""

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

import fosmc
from fosmc import control, robots, scenarios
from fosmc.sim import _loop

from .test_user_kernels import allocating_pd_law

SC = scenarios.paper_case(2, 0.05)
CTRL = control.AFoFxNTSM.paper()
ROBOT = robots.Puma560()

CHILD = """
import json, fosmc
from fosmc import control, robots, scenarios
from fosmc.sim import _loop
r = fosmc.simulate(robots.Puma560(), control.AFoFxNTSM.paper(), scenarios.paper_case(2, 0.05),
                   control_dt=1e-3)
k = robots.Puma560().kernel()
sc = scenarios.paper_case(2, 0.05)
loop = _loop.loop_for(k.forward_dynamics(), control.AFoFxNTSM.paper().lower(3, 1e-3, 0.05).law,
                      k.mass_bias, k.mass_bias, sc.reference, sc.external)
print(json.dumps({"hits": sum(loop.stats.cache_hits.values()), "module": loop.py_func.__module__,
                  "q": r.q[-1].tolist()}))
"""


def _kernels():
    k = ROBOT.kernel()
    law = CTRL.lower(3, 1e-3, SC.horizon).law
    return (k.forward_dynamics(), law, k.mass_bias, k.mass_bias, SC.reference, SC.external)


def _child(cache):
    env = {**os.environ, "FOSMC_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_the_loop_from_the_cache(tmp_path):
    first = _child(tmp_path)
    second = _child(tmp_path)
    assert first["module"].startswith("fosmc_loop_")
    assert first["hits"] == 0
    assert second["hits"] >= 1
    assert second["q"] == first["q"]
    assert len(list(tmp_path.glob("loops-*/fosmc_loop_*.py"))) == 1


def test_generated_and_in_process_loops_agree_to_the_bit(monkeypatch):
    cached = fosmc.simulate(ROBOT, CTRL, SC, control_dt=1e-3)
    monkeypatch.setenv("FOSMC_CACHE_DIR", "off")
    assert _loop.cache_dir() is None
    loop = _loop.loop_for.__wrapped__(*_kernels())
    assert loop.py_func.__module__ == "fosmc.sim._loop"  # compiled here, not generated
    monkeypatch.setattr(_loop, "loop_for", lambda *k: loop)
    fresh = fosmc.simulate(ROBOT, CTRL, SC, control_dt=1e-3)
    np.testing.assert_array_equal(fresh.q, cached.q)
    np.testing.assert_array_equal(fresh.tau, cached.tau)


def test_only_fosmc_kernels_are_generated(tmp_path, monkeypatch):
    monkeypatch.setenv("FOSMC_CACHE_DIR", str(tmp_path))
    kernels = list(_kernels())
    assert _loop.loop_for.__wrapped__(*kernels).py_func.__module__.startswith("fosmc_loop_")
    kernels[1] = allocating_pd_law  # a user's law: its changes are not in the source hash
    assert _loop.loop_for.__wrapped__(*kernels).py_func.__module__ == "fosmc.sim._loop"


def test_a_module_edited_by_hand_is_not_used(tmp_path):
    kernels = dict(zip(_loop.ROLES, _kernels(), strict=True))
    loop = _loop._generated_loop(kernels, tmp_path)
    (path,) = tmp_path.glob("loops-*/fosmc_loop_*.py")
    assert loop.py_func.__module__ == path.stem
    path.write_text(path.read_text() + "\n# edited\n")
    del sys.modules[path.stem]
    with pytest.warns(_loop.LoopCacheWarning, match="not the module fosmc generates"):
        loop = _loop._generated_loop(kernels, tmp_path)
    assert loop.py_func.__module__ == "fosmc.sim._loop"


def test_prune_keeps_the_newest_source_folders(tmp_path):
    for i in range(6):
        d = tmp_path / f"loops-{i}"
        d.mkdir()
        (d / "x.py").write_text("")
        os.utime(d, (time.time() - 100 * (6 - i),) * 2)  # loops-5 is the newest
    _loop._prune(tmp_path, keep=tmp_path / "loops-0", most=3)
    assert sorted(d.name for d in tmp_path.iterdir()) == ["loops-0", "loops-3", "loops-4",
                                                           "loops-5"]  # fmt: skip
