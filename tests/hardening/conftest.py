"""Every process a hardening test started is reaped after it (see ``_util``)."""

import pytest

from . import _util


@pytest.fixture(autouse=True)
def _reap_processes():
    """Kill what a test left running and close its pipes, even after a timeout."""
    yield
    _util.reap()
