"""``fosmc realism``: do the paper's claims survive a real PUMA 560?

The paper simulates an ideal arm. This study runs every controller of its
comparison, with the paper's and with fairly tuned gains, under each
condition a real PUMA 560 imposes, one at a time and combined, and judges
each claim under each condition.

Modules, one concept each:

- :mod:`.sources`: the PUMA 560 torque limits, gear ratios, encoder counts and
  payload, with their published sources;
- :mod:`.startup`: the blended start (condition 8), a compiled reference kernel;
- :mod:`.conditions`: the condition table and how a run is set up;
- :mod:`.controllers`: the controllers and their paper and tuned gains;
- :mod:`.runner`: the plan, one run, the resumable execution on ``map_tasks``;
- :mod:`.study`: settings, cells (Monte Carlo spread), the staged report folder;
- :mod:`.verdicts`: each claim under each condition;
- :mod:`.report`, :mod:`.figures`: ``realism.md/.html/.json`` and the PNGs;
- :mod:`.cli`: ``add_parser(subparsers)`` and ``main(args)``.
"""

from .study import RealismSettings, run_study

__all__ = ["RealismSettings", "run_study"]
