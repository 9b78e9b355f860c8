"""Which cases of a matrix run by default, and which only with ``-m slow`` (issue 23).

A test over every registered controller compiles a closed loop for each (about
6-12 s apiece from an empty cache on 2 cores). By default it runs for the
paper's law and for computed torque, the two ends of the registry (the most
and the least a loop inlines); the other cases are marked slow, and
``.ci/run`` runs them in its step for the default run's slow cases.
"""

import pytest

REPRESENTATIVES = ("AFoFxNTSM", "ComputedTorquePD")


def every_controller(names, keep=REPRESENTATIVES) -> list:
    """``names`` for ``parametrize``, the ones not in ``keep`` marked slow."""
    return [n if n in keep else pytest.param(n, marks=pytest.mark.slow) for n in names]


def slow_unless(values, keep) -> list:
    """``values`` for ``parametrize``, the ones not in ``keep`` marked slow."""
    return [v if v in keep else pytest.param(v, marks=pytest.mark.slow) for v in values]
