"""fosmc: fractional-order, fixed-time, adaptive sliding-mode control of robot manipulators.

Public surface: :func:`simulate` with its settings (:class:`Drive`, :class:`Bounds`,
:class:`Sensor`), :class:`SimulationResult`, :func:`simulate_batch` (many runs in
one compiled call), and the subpackages
``fractional``, ``robots``, ``control``, ``scenarios``, ``metrics`` and ``theory``.
"""

# First: numba's environment (NUMBA_NUM_THREADS, cache folders), before numba compiles a kernel.
from . import _numba_env  # noqa: F401, I001

# Then numba's IR inliner without its copies of a fresh IR (a third of a loop's compile).
from . import _numba_inline  # noqa: F401
from . import control, fractional, metrics, robots, scenarios, theory
from ._extras import MissingExtraError
from .sim import Bounds, Drive, Sensor, SimulationDiverged, SimulationResult, load
from .simulation import simulate, simulate_batch

__version__ = "0.1.0"

__all__ = [
    "Bounds",
    "Drive",
    "MissingExtraError",
    "Sensor",
    "SimulationDiverged",
    "SimulationResult",
    "__version__",
    "control",
    "fractional",
    "load",
    "metrics",
    "robots",
    "scenarios",
    "simulate",
    "simulate_batch",
    "theory",
]
