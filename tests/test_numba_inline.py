"""numba's inliner without its copies (fosmc._numba_inline) compiles the same code, faster.

Each check compiles in two fresh processes, the patch on and off, with caches
of their own (so that nothing is loaded instead of compiled), and compares the
LLVM IR numba hands to LLVM: it must be equal, text for text. The law alone
is the default check (a tree of six inlined functions, a few seconds); the
whole closed loop of the paper's Case 2 run is the slow one.
"""

import os
import re
import subprocess
import sys
import warnings

import numba
import pytest

from fosmc import _numba_inline

LLVM_OF_LAW = """
import sys, numpy as np
import fosmc, fosmc._numba_inline as patch
from fosmc import control
ck = control.AFoFxNTSM.paper().lower(3, 1e-3, 0.01)
law, n = ck.law, 3
args = (ck.gains, ck.ops, *(np.full(n, 0.1) for _ in range(5)), np.eye(n), np.zeros(n),
        ck.adapt, np.zeros(n), np.zeros(n), np.zeros((6, n)))
law(*args)
open(sys.argv[1], "w").write(law.inspect_llvm(law.signatures[0]))
print(patch.ACTIVE)
"""

LLVM_OF_LOOP = """
import sys
import fosmc, fosmc._numba_inline as patch
from fosmc import control, robots, scenarios
from fosmc.sim import cache
loops = []
bind = cache.loop_for
cache.loop_for = lambda *a: loops.append(bind(*a)) or loops[-1]  # keep the loop simulate runs
fosmc.simulate(robots.Puma560(), control.AFoFxNTSM.paper(), scenarios.paper_case(2, 0.01),
               dt=1e-4, control_dt=1e-4)
loop, = loops
open(sys.argv[1], "w").write(loop.inspect_llvm(loop.signatures[0]))
print(patch.ACTIVE)
"""


def _normal(ir: str) -> str:
    """The LLVM IR with numba's mangled names replaced: their ABI tag differs between processes
    (with the patch or without), and so does the length of the one string that spells one."""
    ir = re.sub(r"_ZN\w+", "SYM", ir)
    return re.sub(r'\[\d+ x i8\] c"missing Environment: SYM', '[N x i8] c"SYM', ir)


def _compiled(code: str, setting: str, tmp_path) -> tuple[bool, str]:
    """Whether the patch was in place, and the normalised LLVM IR, from a fresh process."""
    cache, out_file = tmp_path / f"numba-{setting}", tmp_path / f"{setting}.ll"
    cache.mkdir(mode=0o700)
    env = {**os.environ, _numba_inline.ENV: setting, "NUMBA_CACHE_DIR": str(cache),
           "FOSMC_CACHE_DIR": "off"}  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code, str(out_file)], env=env,
                         capture_output=True, text=True, timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.split()[-1] == "True", _normal(out_file.read_text())


def _same_code_both_ways(code: str, tmp_path) -> None:
    (on, ir_on), (off, ir_off) = _compiled(code, "on", tmp_path), _compiled(code, "off", tmp_path)
    assert on and not off  # the patch was in place, then not
    assert len(ir_on) > 10_000 and "fadd" in ir_on  # a real function's code, not an empty one
    assert ir_on == ir_off  # the same LLVM IR, to the character


@pytest.mark.skipif(not _numba_inline.ACTIVE, reason="the patch does not apply to this numba")
def test_the_law_compiles_to_the_same_llvm_ir_with_and_without_the_patch(tmp_path):
    _same_code_both_ways(LLVM_OF_LAW, tmp_path)


@pytest.mark.slow
@pytest.mark.skipif(not _numba_inline.ACTIVE, reason="the patch does not apply to this numba")
def test_the_closed_loop_compiles_to_the_same_llvm_ir_with_and_without_the_patch(tmp_path):
    _same_code_both_ways(LLVM_OF_LOOP, tmp_path)


def test_the_patch_applies_to_the_numba_it_was_written_for():
    """numba 0.59-0.68 have the two copies; a later numba may not (then nothing is patched)."""
    version = tuple(int(x) for x in numba.__version__.split(".")[:2])
    if version > (0, 68):
        pytest.skip(f"numba {numba.__version__}: the patch was written against 0.59-0.68")
    assert _numba_inline.ACTIVE
    from numba.core.inline_closurecall import InlineWorker

    assert InlineWorker.inline_function is _numba_inline._inline_function


def test_a_numba_whose_source_differs_is_not_patched():
    class Other:
        def inline_ir(self, caller_ir, block, i, callee_ir, callee_freevars, arg_typs=None):
            return callee_ir.copy()

        def inline_function(self, caller_ir, block, i, function, arg_typs=None):
            return self.inline_ir(caller_ir, block, i, self.run_untyped_passes(function), ())

    assert _numba_inline._fresh_ir_variant(Other) is None


@pytest.mark.parametrize(("raw", "wanted", "warns"),
                         [("off", False, False), ("0", False, False), ("on", True, False),
                          ("", True, False), ("yes please", True, True)])  # fmt: skip
def test_the_setting_is_read_strictly(monkeypatch, raw, wanted, warns):
    monkeypatch.setenv(_numba_inline.ENV, raw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert _numba_inline._wanted() is wanted
    assert bool(caught) is warns
    if warns:
        assert _numba_inline.ENV in str(caught[0].message)
