"""The compiled interface of the streaming operators, for other compiled code.

A control law or a simulator loop that owns a :class:`~fosmc.fractional.StreamingOperator`'s
arrays (``coefficients`` and ``state``, laid out as described in
:mod:`fosmc.fractional._kernels`) advances them from compiled code with these
functions, and compiles itself with the same fast-math flags:

- :func:`stream_step` advances every channel of any operator by one sample;
- :func:`soe_step_inline` does the same for an SOE operator of non-zero order,
  without dispatch, and is inlined into its caller (check :func:`is_plain_soe`
  when lowering);
- :class:`SoeLanes`, :func:`soe_lanes` and :func:`soe_lanes_step` hold and
  advance the SOE operators of many runs at once, the run innermost (the
  lane engine's control tick, :mod:`fosmc.fractional._soe_lanes`);
- :func:`stream_run` runs an operator over a whole signal;
- :data:`FASTMATH` is the set of LLVM fast-math flags the kernels use
  (reassociation, contraction, no signed zeros; never an assumption of finite
  values);
- :data:`FIRST_SAMPLES` are the accepted values of ``first_sample``.
"""

from ._kernels import FASTMATH, is_plain_soe, soe_step_inline, stream_run, stream_step
from ._plans import FIRST_SAMPLES
from ._soe_lanes import SoeLanes, soe_lanes, soe_lanes_step

__all__ = [
    "FASTMATH",
    "FIRST_SAMPLES",
    "SoeLanes",
    "is_plain_soe",
    "soe_lanes",
    "soe_lanes_step",
    "soe_step_inline",
    "stream_run",
    "stream_step",
]
