"""SimulationResult.load refuses a file that is not a result, naming the file and the problem.

Before: a missing or extra field was a TypeError or KeyError traceback, bad
JSON a JSONDecodeError, a .npy file a TypeError, and inconsistent shapes, NaN,
complex or string arrays and a non-object settings loaded silently.
"""

import json

import numpy as np
import pytest

import fosmc
from fosmc.sim.result import SimulationResult

N, NDOF = 11, 3


def _fields(**changes):
    good = {
        "time": np.arange(N) * 0.1,
        **{k: np.zeros((N, NDOF)) for k in ("q", "qd", "q_ref", "tau", "s")},
        "adaptive": np.zeros((N, 2)),
        "settings": json.dumps({"controller": "X", "dt": 0.1}),
    }
    out = good | changes
    return {k: v for k, v in out.items() if v is not None}


def _write(tmp_path, **changes):
    path = tmp_path / "run.npz"
    np.savez(path, **_fields(**changes))
    return path


def _refused(path, match):
    with pytest.raises(ValueError, match=match) as info:
        SimulationResult.load(path)
    assert str(info.value).startswith(f"{path}: ")
    return str(info.value)


def test_a_valid_file_round_trips(tmp_path):
    res = SimulationResult(**{k: np.asarray(v) for k, v in _fields().items() if k != "settings"},
                           settings={"controller": "X", "gains": {"a": 1.0}})  # fmt: skip
    path = res.save(tmp_path / "ok.npz")
    for back in (SimulationResult.load(path), fosmc.load(path)):
        np.testing.assert_array_equal(back.time, res.time)
        np.testing.assert_array_equal(back.adaptive, res.adaptive)
        assert back.settings == res.settings


def test_no_adaptive_estimates_is_valid(tmp_path):
    back = SimulationResult.load(_write(tmp_path, adaptive=np.zeros((N, 0))))
    assert back.adaptive.shape == (N, 0)


def test_a_file_from_before_the_rename_loads(tmp_path):
    """Files written when the adaptive estimates were called ``gains`` still load."""
    old = _fields()
    old["gains"] = old.pop("adaptive") + 1.0
    path = tmp_path / "old.npz"
    np.savez(path, **old)
    back = SimulationResult.load(path)
    np.testing.assert_array_equal(back.adaptive, old["gains"])


def test_gains_is_a_deprecated_alias_of_adaptive(tmp_path):
    back = SimulationResult.load(_write(tmp_path))
    with pytest.warns(DeprecationWarning, match="use SimulationResult.adaptive"):
        alias = back.gains
    assert alias is back.adaptive


@pytest.mark.parametrize("field", ["time", "q", "adaptive", "settings"])
def test_missing_field(tmp_path, field):
    _refused(_write(tmp_path, **{field: None}), rf"missing field\(s\) {field}; a result holds")


def test_extra_field(tmp_path):
    _refused(_write(tmp_path, extra=np.ones(3)), r"unexpected field\(s\) extra")


def test_missing_and_extra_fields_are_both_named(tmp_path):
    msg = _refused(_write(tmp_path, qd=None, qdot=np.zeros((N, NDOF))), "missing")
    assert "missing field(s) qd" in msg and "unexpected field(s) qdot" in msg


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"time": np.arange(N + 1) * 0.1}, r"time has 12 samples .* q must have shape \(12, 3\)"),
        ({"qd": np.zeros((N, 2))}, r"qd must have shape \(11, 3\), got \(11, 2\)"),
        ({"tau": np.zeros((N - 1, NDOF))}, r"tau must have shape \(11, 3\), got \(10, 3\)"),
        ({"adaptive": np.zeros((N - 1, 2))}, r"adaptive must have shape \(11, k\), got \(10, 2\)"),
        ({"adaptive": np.zeros(N)}, r"adaptive must have shape \(11, k\), got \(11,\)"),
        ({"q": np.zeros(N)}, r"q must have shape \(N, n_dof\)"),
        ({"time": np.zeros((N, 1))}, r"time must have shape \(N,\)"),
        ({"time": np.arange(N)[::-1] * 0.1}, r"time must increase"),
    ],
)
def test_inconsistent_shapes(tmp_path, changes, match):
    _refused(_write(tmp_path, **changes), match)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("field", ["time", "q", "tau", "adaptive"])
def test_non_finite_values(tmp_path, field, bad):
    arr = _fields()[field].copy()
    arr[-1, ...] = bad
    _refused(_write(tmp_path, **{field: arr}), rf"field '{field}' must be finite; entry \(10")


@pytest.mark.parametrize(
    ("q", "what"),
    [(np.zeros((N, NDOF)) + 1j, "complex128"), (np.full((N, NDOF), "a"), "<U1"),
     (np.zeros((N, NDOF), dtype=bool), "bool")],
)  # fmt: skip
def test_arrays_that_are_not_real_numbers(tmp_path, q, what):
    _refused(_write(tmp_path, q=q), rf"field 'q' must hold real numbers, got dtype {what}")


def test_object_array_is_not_unpickled(tmp_path):
    _refused(_write(tmp_path, q=np.array([None, 1], dtype=object)), "field 'q' cannot be read")


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ("{not json", r"settings is not valid JSON"),
        (json.dumps([1, 2]), r"settings must be a JSON object, got list"),
        (np.ones(3), r"settings must be one JSON string, got an array of dtype float64"),
    ],
)
def test_bad_settings(tmp_path, settings, match):
    _refused(_write(tmp_path, settings=settings), match)


def test_npy_file(tmp_path):
    path = tmp_path / "run.npy"
    np.save(path, np.ones(3))
    _refused(path, r"not a .npz archive but a single .npy array of shape \(3,\)")


def test_junk_and_truncated_files(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not an archive")
    _refused(junk, r"not a .npz archive")
    good = _write(tmp_path)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    _refused(cut, r"not a .npz archive|corrupt or truncated")


def test_missing_file_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        SimulationResult.load(tmp_path / "nope.npz")
