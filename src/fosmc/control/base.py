"""Controller base: validated gains, the registry, and lowering to a compiled law.

A controller is *lowered* (:meth:`Controller.lower`) for the compiled loop into
a :class:`~fosmc.law.ControllerKernel`, the law contract of :mod:`fosmc.law`
(the law's signature and the applied-torque rule are written there).
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, TypeVar

import numpy as np

from .._validation import check_range, check_real_array
from ..law import ControllerKernel
from .runtime import Runtime

__all__ = ["Controller", "available", "get", "register"]

_REGISTRY: dict[str, type[Controller]] = {}
G = TypeVar("G", bound=tuple)


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: add a controller to the registry under ``cls.name``.

    Returns
    -------
    type
        ``cls`` itself, now registered (so that it works as a decorator).
    """
    _REGISTRY[cls.name] = cls
    return cls


def available() -> list[str]:
    """Names of the registered controllers.

    Returns
    -------
    list of str
        The registered names, sorted.
    """
    return sorted(_REGISTRY)


def get(name: str) -> type[Controller]:
    """The controller class registered as ``name``; an unknown name lists the valid ones.

    Parameters
    ----------
    name : str
        A registered name (:func:`available`), e.g. ``"AFoFxNTSM"``.

    Returns
    -------
    type
        The :class:`Controller` subclass registered under ``name``.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"unknown controller {name!r}; available: {', '.join(available())}"
        ) from None


class _Gains(type):
    """The controllers' metaclass: an unknown gain keyword is refused with the valid gains."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        if dataclasses.is_dataclass(cls):
            names = [f.name for f in dataclasses.fields(cls) if f.init]
            unknown = [k for k in kwargs if k not in names]
            if unknown:
                raise TypeError(f"{cls.__name__} has no gain {unknown[0]!r}; its gains are "
                                f"{', '.join(names)}")  # fmt: skip
        return super().__call__(*args, **kwargs)


@dataclasses.dataclass(frozen=True)
class Controller(metaclass=_Gains):
    """Base of the controllers: a frozen dataclass of gains plus one compiled law.

    Subclasses declare ``name``, the gain fields, and ``RANGES``, a mapping
    from field name to ``(lo, hi, lo_open, hi_open)``; ``__post_init__``
    validates every field against it, so a bad gain raises a ``ValueError``
    that names the gain, its value and the range (a bool or a string, a
    ``TypeError``). A gain whose default is a tuple (``l_hat0``, ``mbar``)
    must hold real numbers (no bools, strings or None), and an unknown
    keyword is refused with the list of the gains. They implement
    :meth:`_lower`; :meth:`lower` checks what it returns.
    """

    name: ClassVar[str] = "controller"
    RANGES: ClassVar[dict[str, tuple[Any, Any, bool, bool]]] = {}

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name in self.RANGES:
                lo, hi, lo_open, hi_open = self.RANGES[f.name]
                check_range(f.name, getattr(self, f.name), lo, hi, lo_open=lo_open,
                            hi_open=hi_open)  # fmt: skip
            elif isinstance(f.default, tuple):  # a vector of gains: real numbers, named
                v = getattr(self, f.name)
                check_real_array(f.name, v)
                if isinstance(v, (list, tuple)) and any(
                    isinstance(x, (bool, np.bool_)) for x in v
                ):  # np.asarray((True, 0.0)) would be a float array
                    raise TypeError(f"{f.name} must hold real numbers, got a bool in {v!r}")

    def replace(self, **changes: Any) -> Controller:
        """A copy with some gains changed (validated again).

        Returns
        -------
        Controller
            A new controller of the same class, validated like any other.
        """
        return dataclasses.replace(self, **changes)

    def gains_dict(self) -> dict[str, Any]:
        """All fields as a plain dict.

        Returns
        -------
        dict
            Field name -> value, of every field.
        """
        return dataclasses.asdict(self)

    def gain_tuple(self, cls: type[G], **lowered: float) -> G:
        """The law's gains ``cls`` (a NamedTuple of floats), filled from this dataclass.

        Each field of ``cls`` is taken from ``lowered`` (values known only when
        lowering, such as ``control_dt``) or else from the field of that name.

        Parameters
        ----------
        cls : NamedTuple class
            The law's gains.
        **lowered : float
            Values of fields of ``cls`` known only when lowering.

        Returns
        -------
        cls
            A NamedTuple of floats, one per field of ``cls``.

        Raises
        ------
        TypeError
            If a field of ``cls`` is neither (a renamed gain fails here, not as
            a 0), or a keyword of ``lowered`` is no field of ``cls``.
        """
        unknown = [k for k in lowered if k not in cls._fields]
        if unknown:
            raise TypeError(f"{cls.__name__} has no field(s) {', '.join(unknown)}")
        have = {f.name for f in dataclasses.fields(self)}
        missing = [k for k in cls._fields if k not in lowered and k not in have]
        if missing:
            raise TypeError(f"{type(self).__name__} has no field(s) {', '.join(missing)} for "
                            f"its law's gains {cls.__name__}")  # fmt: skip
        return cls(**{k: float(lowered[k] if k in lowered else getattr(self, k))
                      for k in cls._fields})  # fmt: skip

    def lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The compiled law and its checked gains and initial state for ``n_dof`` joints.

        Parameters
        ----------
        n_dof : int
            Number of joints.
        control_dt : float
            Control period, s.
        horizon : float
            Length of the run, s (the fractional operators' memory).

        Returns
        -------
        ControllerKernel
            Checked by :meth:`ControllerKernel.checked`.
        """
        return self._lower(n_dof, control_dt, horizon).checked(n_dof, self.name)

    def runtime(self, robot, control_dt: float, horizon: float, nominal=None):
        """This controller for a user's own loop: one ``step()`` per control period.

        Parameters
        ----------
        robot : Manipulator
            The arm (its model is the nominal model unless ``nominal``).
        control_dt : float
            The control period, s.
        horizon : float
            The longest run, s (the fractional operators' memory).
        nominal : Manipulator, optional
            The controller's model, if not ``robot``'s.

        Returns
        -------
        fosmc.control.runtime.Runtime
        """
        return Runtime(self, robot, control_dt, horizon, nominal=nominal)

    def _lower(self, n_dof: int, control_dt: float, horizon: float) -> ControllerKernel:
        """The unchecked kernel; each controller implements it."""
        raise NotImplementedError
