"""What the batch tests share: a run of a batch against fosmc.simulate and fosmc.metrics."""

import math

import numpy as np

import fosmc
from fosmc import metrics

# The agreement of a batch run with its single run (see fosmc.sim.batch): relative to the
# signal's scale for the trajectories, relative for each metric of fosmc.metrics.summary.
TRAJ_RTOL = 1e-12
METRIC_RTOL = 1e-12


def single(robot, ctrl, scenario, *, dt=1e-4, control_dt=1e-3, nominal=None, drive=None,
           bounds=None):  # fmt: skip
    """``fosmc.simulate`` of one run, or the SimulationDiverged it raises."""
    try:
        return fosmc.simulate(robot, ctrl, scenario, dt=dt, control_dt=control_dt,
                              nominal=nominal, drive=drive, bounds=bounds)  # fmt: skip
    except fosmc.SimulationDiverged as exc:
        return exc


def close(a, b, rtol):
    """Whether arrays a, b agree to ``rtol`` of the largest finite |a|; non-finite ones alike."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    fa, fb = np.isfinite(a), np.isfinite(b)
    if not (np.array_equal(fa, fb) and np.array_equal(a[~fa], b[~fb], equal_nan=True)):
        return False
    scale = max(float(np.max(np.abs(a[fa]), initial=0.0)), 1e-300)
    return bool(np.all(np.abs(a[fa] - b[fb]) <= rtol * scale))


def assert_same_run(batch, b, res, t_w, *, trace=False, traj_rtol=TRAJ_RTOL,
                    metric_rtol=METRIC_RTOL):  # fmt: skip
    """Run ``b`` of ``batch`` equals ``res`` (a result, or a SimulationDiverged)."""
    if isinstance(res, fosmc.SimulationDiverged):
        err = batch.error(b)
        assert err is not None, f"run {b} did not diverge; simulate did: {res}"
        assert err.reason == res.reason
        assert math.isclose(err.time, res.time, rel_tol=1e-12, abs_tol=1e-15)
        for name in ("q", "qd", "tau"):
            assert close(getattr(res, name), getattr(err, name), traj_rtol), name
        assert all(math.isnan(v) for v in batch.summary(b).values())
        return
    assert batch.status[b] == 0, f"run {b} diverged: {batch.error(b)}"
    assert close(res.q[-1], batch.q[b], traj_rtol)
    assert close(res.qd[-1], batch.qd[b], traj_rtol)
    assert batch.settings(b) == res.settings
    want, got = metrics.summary(res, t_w), batch.summary(b)
    assert want.keys() == got.keys()
    for k, v in want.items():
        if math.isinf(v):
            assert got[k] == v, k
        else:
            assert math.isclose(got[k], v, rel_tol=metric_rtol, abs_tol=1e-300), (k, v, got[k])
    if trace:
        tr = batch.traces[b]
        assert np.array_equal(tr.time, res.time)
        for name in ("q", "qd", "q_ref", "tau", "s", "adaptive"):
            assert close(getattr(res, name), getattr(tr, name), traj_rtol), name
        assert tr.settings == res.settings


def varied_runs(ctrl, sc, robot, perturbed):
    """Four runs that differ in gains, scenario, plant and nominal model: four lists."""
    ctrls = [ctrl, ctrl.replace(alpha=0.7, delta4=80.0), ctrl.replace(l_hat0=(0.1, 0.0, 0.2)),
             ctrl.replace(tol=1e-6)]  # fmt: skip
    scs = [sc, sc.replace(q0=np.array([0.1, -0.3, 0.0])),
           sc.replace(external_params=np.array([0.5, 2.0])), sc]  # fmt: skip
    return ctrls, scs, [robot, perturbed, robot, perturbed], [robot, robot, perturbed, perturbed]
