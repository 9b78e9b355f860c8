"""Boundary checks shared by the whole package.

Every public entry point validates its inputs here, so that a bad value is
reported once, with the parameter's name, its value and the range it must
lie in.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


def check_finite_scalar(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    return v


def check_range(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """Check that ``value`` is finite and lies in the interval given by the bounds.

    The error message names the parameter, its value and the interval, for
    example ``order must lie in [-1, 1], got 1.5``. A bool or a string is no
    number here (``True`` is not taken as 1, nor ``"2"`` as 2): a ``TypeError``.
    """
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        v = math.nan
    ok = math.isfinite(v)
    if lo is not None:
        ok &= v > lo if lo_open else v >= lo
    if hi is not None:
        ok &= v < hi if hi_open else v <= hi
    if not ok:
        left = "-inf" if lo is None else f"{lo:g}"
        right = "inf" if hi is None else f"{hi:g}"
        lb = "(" if (lo_open or lo is None) else "["
        rb = ")" if (hi_open or hi is None) else "]"
        raise ValueError(f"{name} must lie in {lb}{left}, {right}{rb}, got {value!r}")
    return v


def check_positive(name: str, value: object) -> float:
    """Check ``value > 0`` and finite."""
    return check_range(name, value, 0.0, None, lo_open=True)


def check_period(name: str, value: object) -> float:
    """A time step or period, s: > 0 and finite; a float32 is read as the decimal it shows.

    ``float(np.float32(1e-4))`` is 9.99999974737875e-05: widening a float32
    keeps its binary value, whose extra digits are noise (a float32 holds
    about 7 significant digits), and ``1e-3`` is then no integer multiple of
    it. The user wrote 1e-4, and a float32's shortest decimal (``str``, which
    reads back as the same float32) is what was written: a float32 or float16
    period is taken as that decimal, as a float64. Any other number is taken
    as it is.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : object
        The period.

    Returns
    -------
    float
        The period, s.
    """
    v = check_positive(name, value)
    if isinstance(value, (np.float32, np.float16)):
        v = float(str(value))
    return v


def check_choice(name: str, value: object, choices: Iterable[str]) -> str:
    """Check that ``value`` is one of ``choices``; the error lists them."""
    choices = tuple(choices)
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"unknown {name} {value!r}; valid values are {listed}")
    return str(value)


def check_real_array(name: str, x: object) -> np.ndarray:
    """Return ``x`` as a float64 array, or raise if it does not hold real numbers.

    Integers and floats are accepted. Complex values (whose imaginary part a
    cast to float would drop), booleans, strings, Python objects and masked
    arrays (whose mask a cast would drop) raise a
    ``TypeError`` that names the parameter and the dtype; a ragged nested list
    raises a ``ValueError``. Values are not checked for finiteness here.
    """
    if isinstance(x, np.ma.MaskedArray):  # np.asarray would drop the mask in silence
        raise TypeError(f"{name} must be a plain array, got a masked array (fill it first: "
                        "x.filled(value))")  # fmt: skip
    if isinstance(x, np.ndarray):
        arr = x
    else:
        try:
            arr = np.asarray(x)
        except ValueError as exc:  # ragged nested sequences
            raise ValueError(f"{name} must be a rectangular array of numbers: {exc}") from None
    if arr.dtype.kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "O": "Python objects",
                "U": "strings", "S": "bytes"}.get(arr.dtype.kind, f"dtype {arr.dtype}")  # fmt: skip
        raise TypeError(
            f"{name} must hold real numbers (int or float), got {what} (dtype {arr.dtype})"
        )
    return np.asarray(arr, dtype=np.float64)


def check_finite_array(name: str, x: object, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``x`` as a float64 array of real, finite numbers, of ``shape`` if given.

    The first non-finite entry is reported by its index and value.
    """
    arr = check_real_array(name, x)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name} must be finite; entry {bad} is {arr[bad]}")
    return arr


def check_bound(name: str, value: object) -> float:
    """Check a threshold ``value > 0``; ``inf`` (no threshold) is allowed, NaN is not."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a real number > 0, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number > 0 (inf for none), got {value!r}") from None
    if not v > 0:  # also NaN
        raise ValueError(f"{name} must lie in (0, inf] (inf for none), got {value!r}")
    return v


def check_int(name: str, value: object, lo: int | None = None, hi: int | None = None) -> int:
    """Return ``value`` as an int, or raise if it is not an integer in ``[lo, hi]``.

    Python and NumPy integers are accepted; a float (even ``3.0``) or a bool
    raises a ``TypeError``, so that no value is silently truncated.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {value!r} of type {type(value).__name__}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        left = "-inf" if lo is None else str(lo)
        right = "inf" if hi is None else str(hi)
        raise ValueError(f"{name} must lie in [{left}, {right}], got {v}")
    return v


def check_type(name: str, value: object, cls: type, what: str | None = None) -> None:
    """Raise a ``TypeError`` naming ``name`` unless ``value`` is an instance of ``cls``."""
    if not isinstance(value, cls):
        what = what or f"a {cls.__module__}.{cls.__qualname__}"
        raise TypeError(f"{name} must be {what}, got {value!r} of type {type(value).__name__}")


def check_signal(name: str, x: object, *, min_len: int = 1) -> np.ndarray:
    """Return ``x`` as a float64 array of shape (N,) or (N, k).

    Raises a ``TypeError`` if ``x`` does not hold real numbers (complex,
    boolean, string or object data, see :func:`check_real_array`), and a
    ``ValueError`` if the shape is wrong, the signal is too short, or a sample
    is NaN or infinite (the index of the first bad sample is reported).
    """
    arr = check_real_array(name, x)
    if arr.ndim not in (1, 2):
        raise ValueError(f"{name} must have shape (N,) or (N, k), got shape {arr.shape}")
    if arr.shape[0] < min_len:
        raise ValueError(f"{name} must hold at least {min_len} samples, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{name} must be finite; sample {tuple(int(i) for i in bad)} is {arr[tuple(bad)]}"
        )
    return arr
