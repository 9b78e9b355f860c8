"""Value checks of the configuration files: types, ranges and gains, with key paths in messages.

Every error is a :class:`ConfigError` naming the file, the key path
(``controller.gains.delta4``) and the reason, so that the command line can
print it on one line. The schema of the sweep files is in
:mod:`fosmc.experiments.sweep.config`; ``fosmc tune`` and the gains files use the
same checks.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from ... import control

__all__ = [
    "ConfigError",
    "check_gains",
    "check_number",
    "check_positive_int",
    "describe",
    "gain_kinds",
    "gain_value",
    "is_real",
    "read_toml",
    "try_gains",
]


class ConfigError(ValueError):
    """A configuration is invalid; the message names the file, the key and the reason.

    Parameters
    ----------
    source : str
        The file (or ``"<python>"``).
    key : str
        The key path, e.g. ``"scenario.horizon"``.
    reason : str
        What is wrong, and what is expected.
    """

    def __init__(self, source: str, key: str, reason: str):
        self.source, self.key, self.reason = source, key, reason
        super().__init__(f"{source}: {key}: {reason}")


def is_real(v: object) -> bool:
    """Whether ``v`` is a real number that is not a boolean (TOML's true/false are not numbers).

    Parameters
    ----------
    v : object
        Any value.

    Returns
    -------
    bool
        True for ints and floats (NumPy's too), False for booleans and anything else.
    """
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def describe(v: object) -> str:
    """A value and its TOML type, for messages: ``true (a boolean)``.

    Parameters
    ----------
    v : object
        Any value.

    Returns
    -------
    str
        The value and the name of its type.
    """
    if isinstance(v, bool | np.bool_):
        return f"{str(bool(v)).lower()} (a boolean)"
    if isinstance(v, str):
        return f"{v!r} (a string)"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list | tuple):
        return f"{list(v)!r} (an array)"
    if isinstance(v, numbers.Integral):
        return f"{v!r} (an integer)"
    if isinstance(v, numbers.Real):
        return f"{v!r} (a number)"
    return f"{v!r} (of type {type(v).__name__})"


def gain_kinds(cls: type) -> dict[str, str]:
    """Each gain's kind, from its ``.paper()`` value.

    Parameters
    ----------
    cls : type
        A controller class.

    Returns
    -------
    dict of str to str
        Gain name -> "number", "string", "boolean" or "array".
    """
    paper = cls.paper()
    kinds = {}
    for f in dataclasses.fields(cls):
        v = getattr(paper, f.name)
        kinds[f.name] = ("string" if isinstance(v, str) else "array" if isinstance(v, tuple | list)
                         else "boolean" if isinstance(v, bool) else "number")  # fmt: skip
    return kinds


EXPECTED = {"number": "a number", "string": "a string", "array": "an array of numbers",
            "boolean": "true or false"}  # fmt: skip


def gain_value(src: str, key: str, kind: str, value: object) -> Any:
    """``value`` checked to be of ``kind`` and normalised (numbers as float, arrays as tuple).

    Parameters
    ----------
    src, key : str
        The file and the key path, for the message.
    kind : str
        One of the kinds of :func:`gain_kinds`.
    value : object
        The value read.

    Returns
    -------
    object
        The normalised value.

    Raises
    ------
    ConfigError
        If the value is not of ``kind``.
    """
    ok = {
        "number": is_real(value),
        "string": isinstance(value, str),
        "boolean": isinstance(value, bool),
        "array": isinstance(value, list | tuple) and len(value) > 0
        and all(is_real(x) for x in value),
    }[kind]  # fmt: skip
    if not ok:
        raise ConfigError(src, key, f"expected {EXPECTED[kind]}, got {describe(value)}")
    if kind == "number":
        return float(value)  # type: ignore[arg-type]
    if kind == "array":
        return tuple(float(x) for x in value)  # type: ignore[union-attr]
    return value


def try_gains(src: str, key: str, cls: type, gains: dict) -> None:
    """Raise a :class:`ConfigError` at ``key`` if ``cls.paper().replace(**gains)`` refuses them.

    Parameters
    ----------
    src, key : str
        The file and the key path, for the message.
    cls : type
        A controller class.
    gains : dict
        Gains over ``.paper()``.
    """
    try:
        cls.paper().replace(**gains)
    except (TypeError, ValueError) as exc:
        raise ConfigError(src, key, str(exc)) from None


def check_gains(src: str, where: str, controller: str, gains: object) -> dict:
    """Check a table of gains for ``controller``; return it normalised.

    Parameters
    ----------
    src : str
        The file, for messages.
    where : str
        The key path of the table (``"controller.gains"``).
    controller : str
        A registered controller name.
    gains : object
        The table read.

    Returns
    -------
    dict
        The gains, numbers as floats and arrays as tuples.

    Raises
    ------
    ConfigError
        Naming ``where.<gain>``, if a key is not a gain of the controller, or a
        value is not of the type of its ``.paper()`` value or not in its range.
    """
    if not isinstance(gains, dict):
        raise ConfigError(src, where, f"must be a table of gain = value, got {describe(gains)}")
    cls = control.get(controller)
    kinds = gain_kinds(cls)
    out = {}
    for k, v in gains.items():
        if k not in kinds:
            raise ConfigError(src, f"{where}.{k}", f"{controller} has no gain {k!r}; its gains "
                              f"are {', '.join(sorted(kinds))}")  # fmt: skip
        out[k] = gain_value(src, f"{where}.{k}", kinds[k], v)
        try_gains(src, f"{where}.{k}", cls, {k: out[k]})
    try_gains(src, where, cls, out)
    return out


def check_positive_int(src: str, key: str, v: object) -> None:
    """Raise a :class:`ConfigError` at ``key`` unless ``v`` is an integer >= 1.

    Parameters
    ----------
    src, key : str
        The file and the key path.
    v : object
        The value.
    """
    if not isinstance(v, int) or isinstance(v, bool) or v < 1:
        raise ConfigError(src, key, f"must be an integer >= 1, got {describe(v)}")


def check_number(src: str, key: str, v: object, lo: float | None, hi: float | None,
                 lo_open: bool = False, hi_open: bool = False) -> None:  # fmt: skip
    """Raise a :class:`ConfigError` at ``key`` unless ``v`` is a finite number in the interval.

    Parameters
    ----------
    src, key : str
        The file and the key path.
    v : object
        The value.
    lo, hi : float or None
        The bounds (None: unbounded).
    lo_open, hi_open : bool
        Whether each bound is excluded.
    """
    if not is_real(v) or not math.isfinite(v):  # type: ignore[arg-type]
        raise ConfigError(src, key, f"must be a finite number, got {describe(v)}")
    if (lo is not None and (v <= lo if lo_open else v < lo)) or (  # type: ignore[operator]
        hi is not None and (v >= hi if hi_open else v > hi)  # type: ignore[operator]
    ):
        rng = f"{'(' if lo_open else '['}{lo}, {hi if hi is not None else 'inf'}{')' if hi_open or hi is None else ']'}"  # noqa: E501
        raise ConfigError(src, key, f"must lie in {rng}, got {v!r}")


def read_toml(path: str | Path) -> dict:
    """Parse a TOML file.

    Parameters
    ----------
    path : path
        The file.

    Returns
    -------
    dict
        Its content.

    Raises
    ------
    ConfigError
        If the file is missing, unreadable, not UTF-8 or not valid TOML (key ``<file>``).
    """
    try:
        return tomllib.loads(Path(path).read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(str(path), "<file>", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "<file>", "is a folder, not a file") from None
    except OSError as exc:
        raise ConfigError(str(path), "<file>", f"cannot read it: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), "<file>", f"not UTF-8 text: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "<file>", f"not valid TOML: {exc}") from None
