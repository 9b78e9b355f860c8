"""Where the test suite's time goes: compile against run, by file (issue 23).

Run:  mkdir -m 700 /tmp/times && FOSMC_TEST_TIMES=/tmp/times pytest
      python tools/test_times.py /tmp/times [--top 25]

``tests/conftest.py`` writes one line a test (its wall time, and the part numba
spent compiling in the test's process); this sums them over the workers: the
total, the compile share, and the files that cost most.
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path)
    p.add_argument("--top", type=int, default=25)
    a = p.parse_args()
    rows = [json.loads(line) for f in sorted(a.folder.glob("times-*.jsonl"))
            for line in f.read_text().splitlines() if line.strip()]  # fmt: skip
    if not rows:
        raise SystemExit(f"no times-*.jsonl in {a.folder}")
    total = sum(r["seconds"] for r in rows)
    comp = sum(r["compile"] for r in rows)
    share = 100 * comp / total
    print(f"{len(rows)} tests, {total:.0f} s of test time over all workers, of which numba "
          f"compiled {comp:.0f} s ({share:.0f} %) in the tests' own processes")  # fmt: skip
    by_file: dict[str, list[float]] = collections.defaultdict(lambda: [0.0, 0.0, 0])
    for r in rows:
        f = by_file[r["test"].split("::")[0]]
        f[0] += r["seconds"]
        f[1] += r["compile"]
        f[2] += 1
    print("\n| file | tests | seconds | compile (s) | run (s) |\n|---|---|---|---|---|")
    for name, (s, c, n) in sorted(by_file.items(), key=lambda kv: -kv[1][0])[: a.top]:
        print(f"| {name} | {n} | {s:.1f} | {c:.1f} | {s - c:.1f} |")


if __name__ == "__main__":
    main()
