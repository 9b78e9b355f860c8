"""A trace with NaN is refused before a video is written (issue 27)."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("mujoco")

import fosmc
from fosmc import control, robots, scenarios
from fosmc.mujoco import render


def test_a_nan_trace_is_refused_and_nothing_is_written(tmp_path):
    robot = robots.puma560_corke(3)
    res = fosmc.simulate(robot, control.SMC.paper(), scenarios.joint_sinusoid(3, horizon=0.05))
    for name in ("q", "q_ref"):
        bad = getattr(res, name).copy()
        bad[7, 2] = np.nan
        path = tmp_path / f"{name}.gif"
        with pytest.raises(ValueError, match=f"result.{name} must be finite to be drawn; sample 7"):
            render(robot, dataclasses.replace(res, **{name: bad}), path)
        assert not path.exists()
