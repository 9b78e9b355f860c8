"""Tests' shorthand: the drive and bound options of ``fosmc.simulate`` by their flat names."""

from fosmc import Bounds, Drive

DRIVE = ("tau_max", "sensor", "noise", "seed", "delay")
BOUNDS = {"q_bound": "q", "tau_bound": "tau"}


def as_settings(**kw):
    """``kw`` with ``tau_max=…``, ``q_bound=…`` etc. folded into ``drive=`` and ``bounds=``.

    The settings objects are built here, so that a bad value raises where the test
    expects the call to raise.
    """
    drive = {k: kw.pop(k) for k in DRIVE if k in kw}
    bounds = {v: kw.pop(k) for k, v in BOUNDS.items() if k in kw}
    if drive:
        kw["drive"] = Drive(**drive)
    if bounds:
        kw["bounds"] = Bounds(**bounds)
    return kw
