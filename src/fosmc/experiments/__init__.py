"""Experiments built on the simulator: the controller comparison and the paper's reproduction."""

from .compare import ComparisonRow, compare, write_comparison
from .reproduce.settings import ReproduceSettings
from .reproduce.study import reproduce

__all__ = ["ComparisonRow", "ReproduceSettings", "compare", "reproduce", "write_comparison"]
