"""Scenario.reference_at: the compiled loop over the times gives the Python loop's samples."""

import numpy as np

from fosmc import scenarios
from fosmc.experiments.realism.startup import blended_scenario


def _python_loop(sc, t):
    out = [np.empty((t.size, sc.n_dof)) for _ in range(3)]
    for k, tk in enumerate(t):
        sc.reference(tk, sc.reference_params, out[0][k], out[1][k], out[2][k])
    return out


def test_the_compiled_reference_loop_gives_each_sample_to_the_bit():
    t = np.linspace(0.0, 20.0, 200_001)
    case2 = scenarios.paper_case(2, 20.0)
    cases = [case2, scenarios.joint_sinusoid(6, horizon=5.0),
             blended_scenario(case2, case2.q0 + np.array([0.01, -0.02, 0.005]))]  # fmt: skip
    for sc in cases:
        got, want = sc.reference_at(t), _python_loop(sc, t)
        for g, w in zip(got, want, strict=True):
            assert np.array_equal(g, w)
        one = sc.reference_at(t[7])  # one time: the Python call
        assert all(np.array_equal(a[0], b[7]) for a, b in zip(one, got, strict=True))
    # the sinusoid against its closed form, so that a wrong kernel cannot pass both loops
    q, qd, qdd = case2.reference_at(t)
    w = np.pi / 5
    assert np.allclose(q[:, 0], np.cos(w * t) - 1, atol=1e-15)
    assert np.allclose(qd[:, 1], -w * np.sin(w * t + np.pi / 2), atol=1e-15)
    assert np.allclose(qdd[:, 2], -(w**2) * np.cos(w * t + np.pi / 2), atol=1e-15)
