"""The paper's claims, judged.

The published numbers, the verdicts at equal budgets, their robustness, the readings of
what the paper leaves unstated, and the fair search (:mod:`fosmc.experiments.paper.fair`).
"""

from . import fair
from .adaptation import adaptation_report, uncertainty_norm
from .claims import COMPARATIVE, TIE, TOL, Comparative, choose, comparative_verdict
from .one_controller_claims import (
    alpha_verdict,
    drift_verdict,
    error_fixed_time_verdict,
    reaching_verdict,
)
from .readings import INITIAL, closest, reading_scenario, readings_table
from .robustness import BASE, Setting, apply_controller, run_summaries, setting_scenario, toggles
from .verdicts import FrontComparison, Verdict, best_within, compare_fronts, pairwise

__all__ = [
    "BASE",
    "COMPARATIVE",
    "INITIAL",
    "TIE",
    "TOL",
    "Comparative",
    "FrontComparison",
    "Setting",
    "Verdict",
    "adaptation_report",
    "alpha_verdict",
    "apply_controller",
    "best_within",
    "choose",
    "closest",
    "comparative_verdict",
    "compare_fronts",
    "drift_verdict",
    "error_fixed_time_verdict",
    "fair",
    "pairwise",
    "reaching_verdict",
    "reading_scenario",
    "readings_table",
    "run_summaries",
    "setting_scenario",
    "toggles",
    "uncertainty_norm",
]
