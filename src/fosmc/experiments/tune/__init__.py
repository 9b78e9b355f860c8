"""Gain tuning with Optuna.

A weighted objective over a sweep's runs, resumable, and the gains files it writes.
"""

from .config import TUNE_KEYS, WEIGHTS, gains_from_toml, read_config
from .search import objective_value, tune

__all__ = ["TUNE_KEYS", "WEIGHTS", "gains_from_toml", "objective_value", "read_config", "tune"]
