"""Optional dependencies: import one, or say which fosmc extra installs it."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["MissingExtraError", "require"]


class MissingExtraError(RuntimeError):
    """An optional dependency is not installed; the message names the extra to install."""


def require(module: str, extra: str, what: str) -> Any:
    """Import ``module``, or raise :class:`MissingExtraError` naming ``fosmc[extra]``.

    Parameters
    ----------
    module : str
        The module to import.
    extra : str
        The fosmc extra that installs it.
    what : str
        What needs it, for the message.

    Returns
    -------
    module
        The imported module.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{what} needs the optional dependency {exc.name or module!r}: "
            f"pip install 'fosmc[{extra}]'"
        ) from None
