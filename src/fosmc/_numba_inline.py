"""numba's IR-level inliner without its two copies of each fresh callee IR (a third off a compile).

fosmc's loops are one compiled function each: the law, the nominal model and
the plant are inlined into the loop at numba-IR level (``inline="always"``,
:mod:`fosmc.sim.cache`). numba's ``InlineInlinables`` pass inlines a callee
through ``InlineWorker.inline_function``, which builds the callee's IR afresh
(``run_untyped_passes``, nested callees inlined in turn) and hands it to
``InlineWorker.inline_ir``; that method deep-copies the IR it is given, block
by block, then deep-copies the copy to return it unmutated. For a fresh IR
neither copy is needed: nothing else holds it, and numba's one caller of
``inline_function`` (``untyped_passes.InlineInlinables._do_work``) discards
the returned copy. The copies are most of a loop's compile: each block's
``copy.deepcopy`` copies every ``Var``'s scope, so one copy costs the number
of blocks times the number of variables, and it is paid again at every level
of the inlined tree. numba's maintainers know the cost (numba issues #8989
and #9204; the same remedy, a flag that skips the copy of a fresh IR, is
numba-cuda's pull request #689); numba 0.68 still makes both copies.

:func:`install` therefore gives ``InlineWorker`` an ``inline_function`` that
passes its fresh IR to a variant of numba's own ``inline_ir`` with the two
copies taken out. The variant is numba's installed source with two
statements replaced, compiled in numba's module (no code of numba's is
copied into fosmc): where the installed numba's source does not have those
statements exactly once, or ``inline_function`` is not the two-step function
described above, nothing is patched and numba compiles as it always does.
``inline_ir`` itself, which numba's typed passes call with cached IR that must
be copied, is left as it is.

The compiled code is the same, instruction for instruction: only how the IR
is copied changes, not what it holds (``tests/test_numba_inline.py``
compiles fosmc's laws and a loop both ways, in two processes, and requires
equal LLVM IR). The measured gain is in ``docs/speed.md`` ("Compile time";
``python benchmarks/bench_compile.py``). ``FOSMC_NUMBA_INLINE=off`` turns the
patch off.
"""

from __future__ import annotations

import inspect
import os
import textwrap
import warnings

__all__ = ["ACTIVE", "ENV", "install"]

ENV = "FOSMC_NUMBA_INLINE"
# The statements of numba's InlineWorker.inline_ir that copy the callee's IR, and what the
# variant for a fresh IR has in their place: nothing to copy, and nothing to return unmutated.
_COPY_IN = "callee_ir = copy_ir(callee_ir)"
_COPY_OUT = "callee_ir_original = copy_ir(callee_ir)"
_NO_COPY_IN = "pass  # fosmc: the callee's IR is fresh (inline_function), no copy needed"
_NO_COPY_OUT = "callee_ir_original = None  # fosmc: the one caller discards it"
# inline_function's body as numba 0.59-0.68 write it: build the IR, then inline it.
_FUNCTION_STEPS = ("self.run_untyped_passes(function)", "return self.inline_ir(")

ACTIVE = False  # whether install() patched numba's inliner (in this process)


def _wanted() -> bool:
    raw = os.environ.get(ENV)
    if raw is None or raw.strip().lower() in ("", "on", "1"):
        return True
    if raw.strip().lower() in ("off", "0"):
        return False
    msg = f"{ENV}={raw!r} is neither 'on' nor 'off'; numba's inliner is patched (the default)"
    warnings.warn(msg, RuntimeWarning, stacklevel=3)
    return True


def _fresh_ir_variant(worker: type):
    """numba's ``inline_ir`` without its copies, or None if its source is not as expected."""
    try:
        src = textwrap.dedent(inspect.getsource(worker.inline_ir))
        steps = inspect.getsource(worker.inline_function)
    except (OSError, TypeError):  # no source installed
        return None
    if src.count(_COPY_IN) != 1 or src.count(_COPY_OUT) != 1:
        return None
    if not all(steps.count(s) == 1 for s in _FUNCTION_STEPS):
        return None
    src = src.replace(_COPY_IN, _NO_COPY_IN).replace(_COPY_OUT, _NO_COPY_OUT)
    module = inspect.getmodule(worker)
    namespace: dict = {}
    code = compile(src, f"<fosmc: {module.__name__}.inline_ir for a fresh IR>", "exec")
    exec(code, vars(module), namespace)  # numba's own source, two statements replaced
    return namespace["inline_ir"]


def _inline_function(self, caller_ir, block, i, function, arg_typs=None):
    """``InlineWorker.inline_function``: the callee's fresh IR, inlined without copies.

    Parameters
    ----------
    self : numba.core.inline_closurecall.InlineWorker
    caller_ir, block, i, function, arg_typs
        As for numba's ``InlineWorker.inline_function``.

    Returns
    -------
    tuple
        numba's ``(callee_ir_original, callee_blocks, var_dict, new_blocks)``,
        with None for the unmutated copy, which is not made.
    """
    callee_ir = self.run_untyped_passes(function)
    freevars = function.__code__.co_freevars
    return self._fosmc_inline_fresh_ir(caller_ir, block, i, callee_ir, freevars, arg_typs=arg_typs)


def install() -> bool:
    """Patch numba's ``InlineWorker.inline_function`` (once), unless turned off or not applicable.

    Returns
    -------
    bool
        Whether the patch is in place (also :data:`ACTIVE`).
    """
    global ACTIVE
    if ACTIVE or not _wanted():
        return ACTIVE
    from numba.core.inline_closurecall import InlineWorker

    variant = _fresh_ir_variant(InlineWorker)
    if variant is None:
        return False
    InlineWorker._fosmc_inline_fresh_ir = variant
    InlineWorker.inline_function = _inline_function
    ACTIVE = True
    return True


install()  # at import of fosmc, before any of its kernels compiles
