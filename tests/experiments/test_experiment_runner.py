"""The experiment runner: files on disk, resuming, refusing a foreign folder, worker processes."""

from __future__ import annotations

import csv
import io
import shutil
from pathlib import Path

import pytest

from activeobs.core.errors import ActiveObsError
from activeobs.experiments.experiment import (
    CSV_FIELDS,
    RunKey,
    load_records,
    run_experiment,
    run_path,
    trace_path,
    varying_schemes,
)
from activeobs.scenario import Scenario, parse_scenario

SCHEMES = ("active", "reactive")
RUNS = 2


def _files(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` (hidden ones included), by relative path."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _mtimes(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*.json*")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory, missing_book: Scenario) -> Path:
    """A finished experiment, made once: the bytes every other way of running must give."""
    out = tmp_path_factory.mktemp("reference")
    run_experiment(missing_book, SCHEMES, runs=RUNS, out_dir=out)
    return out


def test_one_record_and_trace_per_run_and_nothing_half_written(
    reference: Path, missing_book: Scenario
) -> None:
    seeds = [missing_book.seed + i for i in range(RUNS)]
    stems = sorted(f"{s}-{seed}" for s in SCHEMES for seed in seeds)
    assert sorted(p.stem for p in (reference / "runs").iterdir()) == stems
    assert sorted(p.stem for p in (reference / "traces").iterdir()) == stems
    assert not [p for p in reference.rglob(".*") if p.is_file()]  # no temporary file left
    stored = parse_scenario((reference / "scenario.yaml").read_text(encoding="utf-8"))
    assert stored == missing_book
    assert '"activeobs"' in (reference / "version.json").read_text(encoding="utf-8")


def test_summary_has_one_row_per_run(reference: Path) -> None:
    rows = list(csv.DictReader(io.StringIO((reference / "summary.csv").read_text())))
    assert len(rows) == len(SCHEMES) * RUNS
    assert tuple(rows[0]) == CSV_FIELDS
    records = {(r.metrics.scheme, r.metrics.seed): r.metrics for r in load_records(reference)}
    for row in rows:
        m = records[(row["scheme"], int(row["seed"]))]
        assert float(row["path_length_m"]) == pytest.approx(m.path_length_m, abs=1e-3)
        assert int(row["failed_task_behaviors"]) == m.failed_task_behaviors


def test_rerun_skips_every_finished_run(
    tmp_path: Path, reference: Path, missing_book: Scenario
) -> None:
    out = tmp_path / "exp"
    shutil.copytree(reference, out)
    before = _mtimes(out)
    calls: list[tuple[RunKey, bool]] = []
    run_experiment(
        missing_book, SCHEMES, runs=RUNS, out_dir=out, progress=lambda k, s: calls.append((k, s))
    )
    assert len(calls) == len(SCHEMES) * RUNS
    assert all(skipped for _, skipped in calls)
    after = _mtimes(out)
    runs_and_traces = [k for k in before if k.startswith(("runs/", "traces/"))]
    assert runs_and_traces and all(before[k] == after[k] for k in runs_and_traces)


def test_more_runs_later_only_adds_the_new_seeds(
    tmp_path: Path, reference: Path, missing_book: Scenario
) -> None:
    out = tmp_path / "exp"
    shutil.copytree(reference, out)
    done: list[RunKey] = []
    run_experiment(
        missing_book,
        ("active",),
        runs=RUNS + 1,
        out_dir=out,
        progress=lambda k, skipped: None if skipped else done.append(k),
    )
    assert done == [RunKey("active", missing_book.seed + RUNS)]


def test_interrupted_experiment_resumes_and_keeps_earlier_results(
    tmp_path: Path, reference: Path, missing_book: Scenario
) -> None:
    """A killed experiment leaves finished runs, maybe a trace without its run file (killed
    between the two writes) and half-written temporary files. The rerun keeps the finished run
    untouched, redoes the rest, removes the leftovers, and ends with the reference bytes."""
    out = tmp_path / "exp"
    finished, half_done = RunKey("active", missing_book.seed), RunKey("reactive", missing_book.seed)
    for path in (run_path(reference, finished), trace_path(reference, finished)):
        target = out / path.relative_to(reference)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
    trace_path(out, half_done).write_bytes(trace_path(reference, half_done).read_bytes()[:100])
    partial = out / "runs" / f".{half_done.stem}.json.k3j2l1.tmp"
    partial.write_bytes(run_path(reference, half_done).read_bytes()[:50])
    finished_mtime = run_path(out, finished).stat().st_mtime_ns

    calls: list[tuple[RunKey, bool]] = []
    run_experiment(
        missing_book, SCHEMES, runs=RUNS, out_dir=out, progress=lambda k, s: calls.append((k, s))
    )

    assert [k for k, skipped in calls if skipped] == [finished]
    assert run_path(out, finished).stat().st_mtime_ns == finished_mtime
    assert not partial.exists()
    assert _files(out) == _files(reference)


def test_a_failing_run_keeps_the_runs_before_it(tmp_path: Path, missing_book: Scenario) -> None:
    with pytest.raises(ActiveObsError, match="unknown scheme 'nope'"):
        run_experiment(missing_book, ("active", "nope"), runs=1, out_dir=tmp_path)
    assert run_path(tmp_path, RunKey("active", missing_book.seed)).is_file()
    assert not (tmp_path / "summary.csv").exists()


def test_a_folder_of_another_scenario_is_refused(
    tmp_path: Path, reference: Path, no_moves: Scenario
) -> None:
    out = tmp_path / "exp"
    shutil.copytree(reference, out)
    before = _files(out)
    with pytest.raises(ActiveObsError, match="holds results of another experiment"):
        run_experiment(no_moves, SCHEMES, runs=RUNS, out_dir=out)
    assert _files(out) == before


def test_two_worker_processes_write_the_same_bytes(
    tmp_path: Path, reference: Path, missing_book: Scenario
) -> None:
    calls: list[RunKey] = []
    run_experiment(
        missing_book,
        SCHEMES,
        runs=RUNS,
        out_dir=tmp_path,
        jobs=2,
        progress=lambda k, skipped: calls.append(k),
    )
    assert sorted(calls, key=lambda k: k.stem) == sorted(
        (RunKey(s, missing_book.seed + i) for s in SCHEMES for i in range(RUNS)),
        key=lambda k: k.stem,
    )
    assert _files(tmp_path) == _files(reference)


def test_runs_without_randomness_are_identical(reference: Path) -> None:
    assert varying_schemes(load_records(reference)) == []


def test_noise_varies_runs_across_seeds_but_not_for_one_seed(
    tmp_path: Path, noisy: Scenario
) -> None:
    """Camera misses and duration jitter come from the seed: other seeds, other runs; the
    same seed again, the same bytes."""
    a, b = tmp_path / "a", tmp_path / "b"
    records = run_experiment(noisy, ("active",), runs=4, out_dir=a)
    assert varying_schemes(records) == ["active"]
    assert len({r.metrics.total_time_s for r in records}) > 1
    run_experiment(noisy, ("active",), runs=4, out_dir=b)
    assert _files(a) == _files(b)


def test_reading_results_from_a_folder_that_is_not_one(tmp_path: Path) -> None:
    with pytest.raises(ActiveObsError, match="no such folder"):
        load_records(tmp_path / "missing")
    with pytest.raises(ActiveObsError, match="no runs/ folder"):
        load_records(tmp_path)
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "active-1.json").write_text("{not json")
    with pytest.raises(ActiveObsError, match="not a run result"):
        load_records(tmp_path)
