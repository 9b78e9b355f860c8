"""How far apart are two full `fosmc realism` studies? (rounding sensitivity)

Run, for example, the study twice, once compiled for another CPU target:

    fosmc realism --out RZ
    NUMBA_CPU_NAME=x86-64 FOSMC_CACHE_DIR=/tmp/lc86 fosmc realism --out RZ86
    python tools/compare_realism.py RZ RZ86

It prints the compile platform of each (from ``MANIFEST.json``), the verdict
cells (claim x condition x gain set) that differ, the cells whose divergence
count differs, and, per metric, the largest relative change of a cell's median
with the cell where it happens. It exits with 1 if a verdict or a divergence
count differs.

It compares two runs of the same study only. Two studies with other settings
(seeds, horizon, step, fair data), or whose conditions, controllers, claims or
metrics are not the same on both sides, are refused, with what is on one side
only or what differs (a condition present in one study alone is not compared
with nothing, nor skipped without a word: a difference of what was run is no
rounding difference). A folder that is missing, empty, or not a finished full
``fosmc realism`` (no readable ``realism.json`` and ``MANIFEST.json``, JSON of
another shape, the folder of another command, a ``--quick`` study) is refused
too. Each refusal is one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

sys.path.insert(0, str(Path(__file__).resolve().parent))

import study_folder as sf

TOOL = "compare_realism"


def refuse(message: str) -> NoReturn:
    """One line on stderr and exit status 2 (:class:`study_folder.Refused`)."""
    raise sf.Refused(TOOL, message)


def _shape(data: dict, path: Path) -> None:
    """The parts of ``realism.json`` this tool reads, with their types."""

    def need(ok: bool, where: str, what: str) -> None:
        if not ok:
            refuse(f"{path} is not the report of a fosmc realism: {where} {what}")

    for k, kind, name in (("settings", dict, "object"), ("cells", dict, "object"),
                          ("verdicts", list, "array")):  # fmt: skip
        need(isinstance(data.get(k), kind), k, f"must be a JSON {name}")
    for i, v in enumerate(data["verdicts"]):
        need(isinstance(v, dict) and isinstance(v.get("key"), str)
             and isinstance(v.get("per_condition"), dict), f"verdicts[{i}]",
             "must hold a key and per_condition")  # fmt: skip
        for cond, c in v["per_condition"].items():
            fields = ("verdict", "paper_verdict")
            need(
                isinstance(c, dict) and all(isinstance(c.get(f), str) for f in fields),
                f"verdicts[{i}].per_condition.{cond}",
                "must hold verdict and paper_verdict",
            )
    for cond, ents in data["cells"].items():
        need(isinstance(ents, dict), f"cells.{cond}", "must be a JSON object")
        for ent, cell in ents.items():
            where = f"cells.{cond}.{ent}"
            need(isinstance(cell, dict) and isinstance(cell.get("n_diverged"), int)
                 and isinstance(cell.get("metrics"), dict), where,
                 "must hold n_diverged and metrics")  # fmt: skip
            for m, sx in cell["metrics"].items():
                med = sx.get("median", "?") if isinstance(sx, dict) else "?"
                need(med is None or (isinstance(med, int | float) and not isinstance(med, bool)),
                     f"{where}.metrics.{m}.median", "must be a number or null")  # fmt: skip


def load(folder: Path) -> tuple[dict, dict]:
    """The study's ``realism.json`` and ``MANIFEST.json``; one line and exit 2 if not usable."""
    files = sf.check_folder(folder, "realism", {"realism.json": (), "MANIFEST.json": ()}, TOOL)
    data, manifest = files["realism.json"], files["MANIFEST.json"]
    _shape(data, folder / "realism.json")
    return data, manifest


def _only(what: str, a: set, b: set) -> list[str]:
    out = []
    for side, keys in (("A", sorted(a - b)), ("B", sorted(b - a))):
        if keys:
            out.append(f"{what} only in {side}: {', '.join(map(str, keys))}")
    return out


def same_study(a: dict, b: dict) -> list[str]:
    """What differs between two studies other than rounding (empty if they are the same study).

    The settings, and on either side only: a condition, a controller of a
    condition, a claim, a claim's condition, a metric of a cell.
    """
    diff = [f"settings.{k}: {a['settings'].get(k)!r} against {b['settings'].get(k)!r}"
            for k in sorted(set(a["settings"]) | set(b["settings"]))
            if a["settings"].get(k) != b["settings"].get(k)]  # fmt: skip
    diff += _only("conditions", set(a["cells"]), set(b["cells"]))
    for cond in sorted(set(a["cells"]) & set(b["cells"])):
        x, y = a["cells"][cond], b["cells"][cond]
        diff += _only(f"controllers of {cond}", set(x), set(y))
        for ent in sorted(set(x) & set(y)):
            diff += _only(f"metrics of {ent} under {cond}", set(x[ent]["metrics"]),
                          set(y[ent]["metrics"]))  # fmt: skip
    va, vb = ({v["key"]: v for v in s["verdicts"]} for s in (a, b))
    diff += _only("claims", set(va), set(vb))
    told = set(a["cells"]) ^ set(b["cells"])  # a condition on one side only is said once
    for key in sorted(set(va) & set(vb)):
        diff += _only(f"conditions of the claim {key}", set(va[key]["per_condition"]) - told,
                      set(vb[key]["per_condition"]) - told)  # fmt: skip
    return diff


def verdict_flips(a: dict, b: dict) -> tuple[list[tuple[str, str, str, str, str]], int]:
    """The verdict cells that differ, as (claim, condition, gains, a, b), and the count of all."""
    flips, n = [], 0
    other = {v["key"]: v for v in b["verdicts"]}
    for va in a["verdicts"]:
        vb = other[va["key"]]
        for cond, ca in va["per_condition"].items():
            for field, gains in (("verdict", "tuned"), ("paper_verdict", "paper")):
                n += 1
                x, y = ca[field], vb["per_condition"][cond][field]
                if x != y:
                    flips.append((va["key"], cond, gains, x, y))
    return flips, n


def cell_changes(a: dict, b: dict) -> tuple[list[tuple[str, str, int, int]], dict, int]:
    """Divergence-count changes, the largest relative median change per metric, cell count."""
    diverged, worst, n = [], {}, 0
    for cond, entries in a["cells"].items():
        for ent, x in entries.items():
            y = b["cells"][cond][ent]
            n += 1
            if x["n_diverged"] != y["n_diverged"]:
                diverged.append((cond, ent, x["n_diverged"], y["n_diverged"]))
            for m, sx in x["metrics"].items():
                p, q = sx["median"], y["metrics"][m]["median"]
                if p is None or q is None:
                    continue
                scale = max(abs(p), abs(q))
                r = abs(p - q) / scale if scale > 0 else 0.0
                if r >= worst.get(m, (-1.0,))[0]:
                    worst[m] = (r, cond, ent, p, q)
    return diverged, worst, n


def main(argv: list[str] | None = None) -> int:
    """Print the comparison; return 1 if a verdict or a divergence count differs."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="the output folder of a full fosmc realism")
    ap.add_argument("b", type=Path, help="another one")
    args = ap.parse_args(argv)
    (a, ma), (b, mb) = load(args.a), load(args.b)
    diff = same_study(a, b)
    if diff:
        refuse(f"{args.a} (A) and {args.b} (B) are not runs of the same study, so their "
                      f"differences are not rounding: {'; '.join(diff)}")  # fmt: skip
    for name, m in (("a", ma), ("b", mb)):
        p = m.get("platform", {})
        print(f"{name}: platform {p.get('fingerprint', 'unknown')} (cpu {p.get('cpu', '?')}, "
              f"numba {p.get('numba', '?')}, python {p.get('python', '?')})")  # fmt: skip
    flips, n_verdicts = verdict_flips(a, b)
    diverged, worst, n_cells = cell_changes(a, b)
    print(f"verdict cells that differ: {len(flips)} of {n_verdicts}")
    for claim, cond, gains, x, y in flips:
        print(f"  {claim} under {cond} ({gains} gains): {x} -> {y}")
    print(f"cells whose divergence count differs: {len(diverged)} of {n_cells}")
    for cond, ent, x, y in diverged:
        print(f"  {ent} under {cond}: {x} -> {y} diverged")
    print("largest relative change of a cell's median, per metric:")
    for m, (r, cond, ent, p, q) in sorted(worst.items()):
        print(f"  {m}: {r:.3g} ({ent} under {cond}: {p:.4g} -> {q:.4g})")
    return 1 if flips or diverged else 0


if __name__ == "__main__":
    sys.exit(main())
