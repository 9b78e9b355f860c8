"""The command and the package in a hostile environment (issue 27): no codec error, no traceback.

Each case runs in a fresh process, since numba reads its environment when it is
imported.
"""

import os
import subprocess
import sys

import pytest

from ._util import command

SOE = (
    "import warnings; warnings.simplefilter('default'); import fosmc; from fosmc import fractional;"
    " op = fractional.StreamingOperator(0.5, 1e-3, 'soe', horizon=1.0); print(op.step(1.0))"
)


def _run(args, env, timeout=300):
    full = {**os.environ, **env}
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout, env=full,
                          check=False)  # fmt: skip


@pytest.mark.parametrize("env", [{"PYTHONIOENCODING": "ascii"}, {"LC_ALL": "C", "PYTHONUTF8": "0"}])
def test_output_that_the_locale_cannot_encode_is_spelled_in_ascii(env, tmp_path):
    """``Ξ`` in the bounds and a path with accents ended in a UnicodeEncodeError."""
    out = _run(command("bounds"), env)
    assert out.returncode == 0, out.stderr
    assert "Xi/V3 = 0 in eq. 45" in out.stdout and "Traceback" not in out.stderr
    folder = tmp_path / "résultats"
    folder.mkdir()
    out = _run(command("simulate", "--controller", "SMC", "--scenario", "1", "--horizon",
                       "0.01", "--save", str(folder / "run.npz")), env)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (folder / "run.npz").exists()
    # the path: its bytes, as the locale gave them to argv, or a character escaped
    assert str(folder) in out.stdout or str(folder).replace("é", "\\xe9") in out.stdout


def test_numba_num_threads_zero_is_ignored_with_a_warning():
    out = _run(command("bounds"), {"NUMBA_NUM_THREADS": "0"})
    assert out.returncode == 0, out.stderr
    assert "NUMBA_NUM_THREADS='0' is no number of threads" in out.stderr
    assert "Traceback" not in out.stderr


def test_numba_disable_jit_gives_one_line():
    out = _run(command("simulate", "--scenario", "1", "--horizon", "0.01"),
               {"NUMBA_DISABLE_JIT": "1"})  # fmt: skip
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "fosmc: error: a scenario (its compiled reference and disturbance) needs numba's "
        "compiler, which NUMBA_DISABLE_JIT=1 turns off; unset NUMBA_DISABLE_JIT"
    ]
    code = ("from fosmc import control, robots\ntry:\n    control.SMC.paper().runtime("
            "robots.Puma560(), 1e-3, 1.0)\nexcept RuntimeError as e:\n    print(e)")  # fmt: skip
    out = _run([sys.executable, "-c", code], {"NUMBA_DISABLE_JIT": "1"})
    assert "SMC's compiled law needs numba's compiler" in out.stdout, out.stderr


def test_no_cache_locator_compiles_in_memory_with_one_warning(tmp_path):
    """A read-only install with HOME unset: numba has no cache locator ("no locator available").

    ``NUMBA_CACHE_LOCATOR_CLASSES`` set to a locator that takes no file of fosmc
    gives numba's own error at import, as there.
    """
    env = {"NUMBA_CACHE_LOCATOR_CLASSES": "IPythonCacheLocator",
           "FOSMC_CACHE_DIR": str(tmp_path / "loops")}  # fmt: skip
    out = _run([sys.executable, "-c", SOE], env)
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("CompileCacheWarning") == 1, out.stderr
    assert "compiled in memory" in out.stderr and "Traceback" not in out.stderr


def test_an_unsafe_numba_cache_dir_is_not_used_for_fosmcs_pickles(tmp_path):
    shared, private = tmp_path / "shared", tmp_path / "private"
    shared.mkdir(mode=0o777)
    shared.chmod(0o777)  # whatever the umask
    private.mkdir(mode=0o700)
    out = _run([sys.executable, "-c", SOE], {"NUMBA_CACHE_DIR": str(shared)})
    assert out.returncode == 0, out.stderr
    assert "NUMBA_CACHE_DIR is not used for fosmc's compiled kernels" in out.stderr
    assert "writable by its group and others (mode 777)" in out.stderr
    assert not list(shared.rglob("*.nb[ic]"))  # no pickle written there
    out = _run([sys.executable, "-c", SOE], {"NUMBA_CACHE_DIR": str(private)})
    assert out.returncode == 0 and "CompileCacheWarning" not in out.stderr, out.stderr
    assert list(private.rglob("*.nbi"))  # a private folder is used
