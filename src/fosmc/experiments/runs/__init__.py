"""The study runner: one executor for every study (serial, process pool, Dask), the hashed
run files a study resumes from, the runner that ties them
together (:func:`run_pending`), and the publication of a study's folder whole
(:func:`publish`).
"""

from .executors import (
    cleanup_shielded,
    map_tasks,
    proc_start,
    quiet_interrupted_trials,
    sigint_blocked,
    sigint_ignored,
    stop_processes,
    worker_init,
)
from .publish import MANIFEST, publish
from .runfiles import (
    RUN_FORMAT,
    ConfigChangedError,
    SweepWarning,
    check_fingerprint,
    clear_folder,
    config_dict,
    differences,
    digest,
    fingerprint,
    key_of,
    read_meta,
    remove_temps,
    run_file,
    scan_runs,
    spec_hash,
    warn_problems,
)
from .runner import Executor, Outcome, run_batch, run_pending

__all__ = [
    "MANIFEST",
    "RUN_FORMAT",
    "ConfigChangedError",
    "Executor",
    "Outcome",
    "SweepWarning",
    "check_fingerprint",
    "cleanup_shielded",
    "clear_folder",
    "config_dict",
    "differences",
    "digest",
    "fingerprint",
    "key_of",
    "map_tasks",
    "proc_start",
    "publish",
    "quiet_interrupted_trials",
    "read_meta",
    "remove_temps",
    "run_batch",
    "run_file",
    "run_pending",
    "scan_runs",
    "sigint_blocked",
    "sigint_ignored",
    "spec_hash",
    "stop_processes",
    "warn_problems",
    "worker_init",
]
