"""A sweep's results: the rows of its run files, the tidy table, and a summary.

Each committed run is one row (``index``, ``seed``, ``gain.<name>``, the
drawn scales, the metrics, ``status`` and ``message``); the tidy table
``out/results.parquet`` (CSV without pyarrow) holds them in index order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..._io import atomic_write, atomic_write_text
from ..runs.runfiles import fingerprint, read_meta, scan_runs, warn_problems
from .config import Sweep
from .toml_file import from_config

__all__ = ["read_rows", "stored_sweep", "summarize", "write_table"]


def stored_sweep(out: str | Path) -> Sweep:
    """The sweep recorded in ``out/sweep.json``.

    Parameters
    ----------
    out : path
        A sweep's folder.

    Returns
    -------
    Sweep
        Its description.

    Raises
    ------
    ValueError
        If the folder has no ``sweep.json`` or it is damaged.
    """
    path = Path(out) / "sweep.json"
    if not path.exists():
        raise ValueError(f"{out} has no sweep.json: not a folder of fosmc sweep (or of an older "
                         "fosmc)")  # fmt: skip
    return from_config(read_meta(path, "sweep")["config"], str(path))


def read_rows(out: str | Path, sw: Sweep | None = None, *, warn: bool = True) -> list[dict]:
    """Every committed run of the sweep, sorted by index; other files are not counted.

    Parameters
    ----------
    out : path
        The sweep's folder.
    sw : Sweep, optional
        The sweep; default the one recorded in ``out/sweep.json``.
    warn : bool
        Name the files that are not valid runs of the sweep in a :class:`SweepWarning`.

    Returns
    -------
    list of dict
        The rows.
    """
    out = Path(out)
    sw = stored_sweep(out) if sw is None else sw
    good, problems = scan_runs(out, sw.plan(), fingerprint(sw))
    if warn:
        warn_problems(out / "runs", problems)
    return [good[i] for i in sorted(good)]


def write_table(out: Path, rows: list[dict]) -> Path:
    """Write the tidy table of ``rows`` (Parquet if pyarrow, else CSV), atomically.

    Parameters
    ----------
    out : Path
        The sweep's folder.
    rows : list of dict
        The rows, in index order.

    Returns
    -------
    Path
        ``out/results.parquet`` or ``out/results.csv``.
    """
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
        return atomic_write_text(out / "results.csv", buf.getvalue())
    table = pa.table({c: [r.get(c) for r in rows] for c in cols})
    return atomic_write(out / "results.parquet", lambda fh: pq.write_table(table, fh))


def summarize(rows: list[dict], worst: int = 5) -> str:
    """Distribution of each metric over the successful runs, and the worst runs.

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`read_rows`.
    worst : int
        How many of the worst runs (by max RMS) and of the failed runs to list.

    Returns
    -------
    str
        A few lines of text.
    """
    ok = [r for r in rows if r.get("status") == "ok"]
    lines = [f"{len(rows)} runs: {len(ok)} ok, {len(rows) - len(ok)} failed"]
    skip = {"index", "seed", "status", "message", "disturbance_scale", "uncertainty_scale"}
    keys = [k for k in (ok[0] if ok else {}) if k not in skip and not k.startswith("gain.")]
    if ok:
        lines.append(f"{'metric':<24}{'min':>11}{'median':>11}{'mean':>11}{'p95':>11}{'max':>11}")
        for k in keys:
            v = np.array([r[k] for r in ok], dtype=float)
            fin = v[np.isfinite(v)]
            if fin.size == 0:
                lines.append(f"{k:<24}{'(no finite values)':>55}")
                continue
            q = [fin.min(), np.median(fin), fin.mean(), np.percentile(fin, 95), fin.max()]
            lines.append(f"{k:<24}" + "".join(f"{x:>11.4g}" for x in q))
        rms_keys = [k for k in keys if k.startswith("rms")]
        if rms_keys:
            ranked = sorted(ok, key=lambda r: -max(r[k] for k in rms_keys))[:worst]
            lines.append(f"worst {len(ranked)} runs by max RMS:")
            for r in ranked:
                g = ", ".join(f"{k[5:]}={v:.4g}" for k, v in r.items()
                              if k.startswith("gain.") and isinstance(v, float))  # fmt: skip
                lines.append(f"  run {r['index']}: max RMS {max(r[k] for k in rms_keys):.4g}"
                             f" {g}")  # fmt: skip
    failed = [r for r in rows if r.get("status") != "ok"]
    for r in failed[:worst]:
        lines.append(f"  run {r['index']} {r['status']}: {r['message'][:160]}")
    return "\n".join(lines)
