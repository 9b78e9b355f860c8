"""Whole-signal operators refuse data that is not real numbers, instead of casting it.

Before: complex input was silently cut to its real part (numpy's ComplexWarning
only), booleans were taken as 0/1 and strings parsed as numbers.
"""

import numpy as np
import pytest

from fosmc import fractional as fr
from fosmc.fractional import arrays

T = np.arange(11) * 0.1


@pytest.mark.parametrize("method", ["gl", "l1", "soe", "oustaloup"])
def test_complex_input_is_refused(method):
    x = T**2 + 1j * T
    with pytest.raises(TypeError, match=r"x must hold real numbers .*complex .*complex128"):
        fr.derivative(x, 0.1, 0.5, method)


def test_complex_input_to_an_integral_is_refused():
    with pytest.raises(TypeError, match="complex"):
        fr.derivative((T + 0j).tolist(), 0.1, -0.5, "trapezoid")


@pytest.mark.parametrize(
    ("x", "what"),
    [
        (np.ones(11, dtype=bool), "booleans"),
        (np.array([1.0, 2.0, 3.0], dtype=object), "Python objects"),
        ([1.0, None, 3.0], "Python objects"),
        (np.array(["1", "2", "3"]), "strings"),
    ],
)
def test_bool_object_and_string_input_is_refused(x, what):
    with pytest.raises(TypeError, match=f"x must hold real numbers .*{what}"):
        fr.derivative(x, 0.1, 0.5)


def test_ragged_input_is_refused():
    with pytest.raises(ValueError, match="x must be a rectangular array"):
        fr.derivative([[1.0, 2.0], [3.0]], 0.1, 0.5)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("method", ["gl", "l1", "soe"])
def test_nan_is_refused_with_its_index(bad, method):
    x = np.ones((11, 2))
    x[4, 1] = bad
    with pytest.raises(ValueError, match=r"x must be finite; sample \(4, 1\)"):
        fr.derivative(x, 0.1, 0.5, method)


@pytest.mark.parametrize("fn", [arrays.gl, arrays.l1])
def test_array_entry_points_refuse_complex(fn):
    with pytest.raises(TypeError, match="complex"):
        fn(T + 1j, 0.1, 0.5, False)


def test_trapezoid_entry_point_refuses_complex():
    with pytest.raises(TypeError, match="complex"):
        arrays.trapezoid(T + 1j, 0.1, -0.5)


def test_integer_input_is_still_accepted_and_unchanged():
    xi = np.arange(11)
    np.testing.assert_array_equal(fr.derivative(xi, 0.1, 0.5), fr.derivative(xi * 1.0, 0.1, 0.5))
    np.testing.assert_array_equal(arrays.gl(xi, 0.1, 0.5, False), fr.derivative(xi, 0.1, 0.5))


@pytest.mark.parametrize("bad", [1 + 2j, np.array([1.0 + 0.5j]), True, "1.0"])
def test_streaming_operator_refuses_non_real_samples(bad):
    from fosmc.fractional import StreamingOperator

    op = StreamingOperator(0.5, 0.1, horizon=1.0)
    with pytest.raises(TypeError, match="must hold real numbers"):
        op.step(bad)
    with pytest.raises(TypeError, match="must hold real numbers"):
        op.run(np.array([bad, bad]))
