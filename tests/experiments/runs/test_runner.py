"""The study runner: the same run files whatever the executor and batch size; resume; keep."""

import json
from functools import partial
from pathlib import Path

import pytest

from fosmc.experiments.runs import Executor, SweepWarning, publish, run_pending, scan_runs
from fosmc.experiments.runs.runner import batches_of, run_batch
from fosmc.experiments.sweep import Sweep, run_many, run_one

SW = Sweep(controller="SMC", runs=3, horizon=0.05, perturbation=0.2, seed=11)


def _rows(folder: Path, fp: str = "fp") -> list[dict]:
    good, problems = scan_runs(folder, SW.plan(), fp)
    assert not problems
    return [good[i] for i in sorted(good)]


def _strip(rows):
    return [{k: v for k, v in r.items() if k != "message"} for r in rows]


def test_rows_do_not_depend_on_executor_workers_or_batch_size(tmp_path):
    job, specs = partial(run_one, SW), SW.plan()
    ref = run_pending(job, specs, tmp_path / "serial", "fp", Executor("serial", batch_size=1))
    assert (ref.total, ref.done_before, ref.executed, ref.failed) == (3, 0, 3, [])
    run_pending(job, specs, tmp_path / "pool", "fp", Executor(None, workers=2, batch_size=2))
    run_pending(job, specs, tmp_path / "dask", "fp", Executor("local", workers=2, batch_size=3))
    many = partial(run_many, SW)  # a task's runs in one compiled call
    for name, ex in (("many1", Executor("serial", batch_size=3)),
                     ("many2", Executor(None, workers=2, batch_size=2))):  # fmt: skip
        run_pending(job, specs, tmp_path / name, "fp", ex, many=many)
    want = _strip(_rows(tmp_path / "serial"))
    assert [r["status"] for r in want] == ["ok"] * 3
    for name in ("pool", "dask", "many1", "many2"):
        assert _strip(_rows(tmp_path / name)) == want, name


def test_batches_hold_one_group_each_in_plan_order():
    specs = list(range(7))
    assert batches_of(specs, 3) == [[0, 1, 2], [3, 4, 5], [6]]
    assert batches_of(specs, 2, group=lambda i: i % 2) == [[0, 2], [4, 6], [1, 3], [5]]
    assert batches_of([], 4) == []


def test_a_batch_whose_trace_could_not_be_written_commits_the_others(tmp_path):
    specs = SW.plan()
    (tmp_path / "runs").mkdir()

    def many(batch):
        return [OSError(28, "No space left on device", "t.npz") if s.index == 1
                else {"index": s.index, "status": "ok"} for s in batch]  # fmt: skip

    out = run_batch(None, specs, str(tmp_path), "fp", None, many)
    assert out["done"] == [0, 2]
    assert out["failed"] == [(1, "unsaved", "t.npz: No space left on device")]
    assert sorted(scan_runs(tmp_path, specs, "fp")[0]) == [0, 2]


def test_a_rerun_runs_only_what_has_no_valid_run_file(tmp_path):
    job, specs = partial(run_one, SW), SW.plan()
    run_pending(job, specs[:2], tmp_path, "fp", Executor("serial"))
    again = run_pending(job, specs, tmp_path, "fp", Executor("serial"))
    assert (again.done_before, again.executed) == (2, 1)
    with pytest.warns(SweepWarning, match="its spec hash differs"):
        other = run_pending(job, specs, tmp_path, "another study", Executor("serial"))
    assert other.done_before == 0  # run files are bound to the study's fingerprint


def _status_of_index(spec) -> dict:
    return {"index": spec.index, "status": "ok" if spec.index % 2 else "error", "message": "x"}


def test_rows_of_a_status_not_kept_are_reported_and_attempted_again(tmp_path):
    specs = SW.plan()
    out = run_pending(_status_of_index, specs, tmp_path, "fp", Executor("serial"), keep=("ok",))
    assert out.failed == [(0, "error", "x"), (2, "error", "x")]
    assert sorted(scan_runs(tmp_path, specs, "fp")[0]) == [1]
    again = run_pending(_status_of_index, specs, tmp_path, "fp", Executor("serial"),
                        keep=("ok",))  # fmt: skip
    assert (again.done_before, again.executed) == (1, 2)


@pytest.mark.parametrize(
    ("kwargs", "err", "match"),
    [
        ({"workers": 0}, ValueError, r"workers must lie in \[1, inf\]"),
        ({"batch_size": 0}, ValueError, r"batch_size must lie in \[1, inf\]"),
        ({"scheduler": 3}, TypeError, "scheduler must be None or a string"),
        ({"scheduler": "tcp://127.0.0.1:1", "workers": 2}, ValueError, "does not apply"),
    ],
)
def test_bad_executor_settings_are_refused(kwargs, err, match):
    with pytest.raises(err, match=match):
        Executor(**kwargs)


def test_publish_replaces_the_folder_whole_or_not_at_all(tmp_path):
    out = tmp_path / "study"
    (out / "runs").mkdir(parents=True)
    (out / "runs" / "run-000000.json").write_text("{}")
    (out / "old.txt").write_text("old report")

    def build(stage: Path) -> str:
        (stage / "report.md").write_text("new report")
        return "built"

    assert publish(out, build, {"study": "t"}, carry=("runs",)) == "built"
    assert sorted(p.name for p in out.iterdir()) == ["MANIFEST.json", "report.md", "runs"]
    manifest = json.loads((out / "MANIFEST.json").read_text())
    assert manifest["study"] == "t" and manifest["files"] == ["report.md", "runs"]
    assert (out / "runs" / "run-000000.json").read_text() == "{}"

    def broken(stage: Path) -> None:
        (stage / "half.md").write_text("half")
        raise RuntimeError("killed while reporting")

    with pytest.raises(RuntimeError, match="killed"):
        publish(out, broken, {"study": "t"})
    assert (out / "report.md").read_text() == "new report"  # the previous folder, as it was
    assert [p.name for p in tmp_path.iterdir()] == ["study"]  # no staging folder left
