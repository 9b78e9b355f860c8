"""Sweeps and Monte Carlo runs.

A TOML (or Python) description, its plan, the runs, the tidy table.
"""

from .checks import (
    ConfigError,
    check_gains,
    check_number,
    check_positive_int,
    describe,
    gain_kinds,
    gain_value,
    is_real,
    read_toml,
    try_gains,
)
from .config import METRICS, Sweep, validate
from .plan import RunDraws, RunSpec, nominal_setup, plan_runs, run_setup
from .registry import ROBOTS, SCENARIOS, URDF_EXAMPLES, default_scenario, make_robot, with_friction
from .study import SweepIncomplete, run_many, run_one, run_sweep
from .tables import read_rows, stored_sweep, summarize, write_table
from .toml_file import FOREIGN, SECTIONS, check_sections, from_config, from_dict, load_sweep

__all__ = [
    "FOREIGN",
    "METRICS",
    "ROBOTS",
    "SCENARIOS",
    "SECTIONS",
    "URDF_EXAMPLES",
    "ConfigError",
    "RunDraws",
    "RunSpec",
    "Sweep",
    "SweepIncomplete",
    "check_gains",
    "check_number",
    "check_positive_int",
    "check_sections",
    "default_scenario",
    "describe",
    "from_config",
    "from_dict",
    "gain_kinds",
    "gain_value",
    "is_real",
    "load_sweep",
    "make_robot",
    "nominal_setup",
    "plan_runs",
    "read_rows",
    "read_toml",
    "run_many",
    "run_one",
    "run_setup",
    "run_sweep",
    "stored_sweep",
    "summarize",
    "try_gains",
    "validate",
    "with_friction",
    "write_table",
]
