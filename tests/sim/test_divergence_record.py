"""A diverged run's record is the whole state at that step, whatever ran before (issue 27).

The loop stops at the first joint that leaves its bound; the row it reports
must hold every joint, not the failing one and memory left by an earlier run.
"""

import numpy as np
import pytest

import fosmc
from fosmc import Bounds, control, robots, scenarios

ROBOT = robots.Puma560()


def _diverged(ctrl, sc, bound):
    with pytest.raises(fosmc.SimulationDiverged) as info:
        fosmc.simulate(ROBOT, ctrl, sc, bounds=Bounds(tau=bound))
    return info.value


def test_the_diverged_row_holds_every_joint_and_not_an_earlier_runs_memory():
    ctrl, sc = control.SMC.paper(), scenarios.paper_case(2, 0.2)
    ref = fosmc.simulate(ROBOT, ctrl, sc)
    bound = 0.9 * np.max(np.abs(ref.tau[:, 0]))
    over = np.abs(ref.tau) > bound
    k = int(np.argmax(over.any(axis=1)))
    assert k > 0 and int(np.argmax(over[k])) < 2  # a joint trips before the last one
    garbage = np.full((ref.q.shape[0] * 7, 3), 1e300)  # leave memory behind to be reused
    del garbage
    first = _diverged(ctrl, sc, bound)
    fosmc.simulate(ROBOT, control.ATDENTSM.paper(), sc)  # another run in between
    again = _diverged(ctrl, sc, bound)
    assert first.time == pytest.approx(k * 1e-4)
    for exc in (first, again):  # the same compiled loop: the same numbers, bit for bit
        np.testing.assert_array_equal(exc.q, ref.q[k])
        np.testing.assert_array_equal(exc.qd, ref.qd[k])
        np.testing.assert_array_equal(exc.tau, ref.tau[k])
