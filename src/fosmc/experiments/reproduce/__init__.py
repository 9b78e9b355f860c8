"""``fosmc reproduce``.

Every figure and table of Sections 5-6 of the paper, with a verdict on each claim.
"""

from .figures import FIGURES, paper_figures
from .report import write_report
from .runs import Runs, run_all
from .settings import ReproduceSettings
from .study import reproduce
from .tables import Tables, write_tables

__all__ = [
    "FIGURES",
    "ReproduceSettings",
    "Runs",
    "Tables",
    "paper_figures",
    "reproduce",
    "run_all",
    "write_report",
    "write_tables",
]
