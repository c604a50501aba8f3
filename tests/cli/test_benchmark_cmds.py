"""`activeobs benchmark random`: files, resuming, crashes recorded, the table's numbers, exit
codes, and the same bytes whatever the number of workers."""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest
from typer.testing import CliRunner

from activeobs.cli.main import app
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.experiments.benchmark import (
    BenchmarkConfig,
    BenchmarkRecord,
    MeanInterval,
    crash_report,
    crashed_record,
    exit_code,
    load_benchmark_record,
    run_benchmark,
    student_t_quantile,
    time_cap_s,
)
from activeobs.experiments.experiment import RunKey, load_records
from activeobs.experiments.random_worlds import TINY_PROFILE, random_library
from activeobs.runtime.outcome import Outcome
from activeobs.scenario import load_scenario
from activeobs.schemes.base import Confidence
from activeobs.schemes.baselines import OracleScheme
from activeobs.schemes.registry import register_scheme, unregister_scheme

runner = CliRunner()
CRASHING = "explodes"
CRASH_MESSAGE = "injected crash for the benchmark test"
SEEDS = (1, 2)
SCHEMES = ("active", "oracle", CRASHING)


class _ExplodingScheme(OracleScheme):
    """The oracle, raising as soon as it is asked about a plan: a bug in a scheme."""

    name = CRASHING

    def offline_observations(
        self, steps: tuple[TaskStep, ...], knowledge: Confidence, now_s: float, threshold: float
    ) -> list[tuple[ObservationKind, Fact, TaskStep]]:
        raise RuntimeError(CRASH_MESSAGE)


@pytest.fixture(autouse=True, scope="module")
def _crashing_scheme() -> Iterator[None]:
    """Registered for this module only (forked workers inherit it), then gone again."""
    register_scheme(CRASHING, _ExplodingScheme)
    yield
    unregister_scheme(CRASHING)


def _args(out: Path, *, jobs: int, schemes: tuple[str, ...] = SCHEMES) -> list[str]:
    return [
        "benchmark",
        "random",
        "--layouts",
        str(len(SEEDS)),
        "--seed",
        str(SEEDS[0]),
        "--profile",
        "tiny",
        "--schemes",
        ",".join(schemes),
        "--jobs",
        str(jobs),
        "--out",
        str(out),
    ]


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, int]:
    """A benchmark made by the command in two worker processes: folder, stdout, exit code."""
    out = tmp_path_factory.mktemp("bench") / "b"
    result = runner.invoke(app, _args(out, jobs=2))
    assert result.exception is None or isinstance(result.exception, SystemExit), result.output
    return out, result.stdout, result.exit_code


def _records(out: Path) -> dict[tuple[str, int], BenchmarkRecord]:
    records = [load_benchmark_record(p) for p in sorted((out / "runs").glob("*.json"))]
    return {(r.metrics.scheme, r.layout_seed): r for r in records}


def test_writes_layouts_runs_traces_summary_table_and_figure(bench: tuple[Path, str, int]) -> None:
    out, _, _ = bench
    for seed in SEEDS:
        assert load_scenario(out / "layouts" / f"{seed}.yaml") == random_library(
            seed, profile=TINY_PROFILE
        )
    stems = sorted(f"{s}-{seed}" for s in SCHEMES for seed in SEEDS)
    assert sorted(p.stem for p in (out / "runs").iterdir()) == stems
    # Every run has its trace, a crashed one up to the crash.
    assert sorted(p.stem for p in (out / "traces").iterdir()) == stems
    assert (out / "summary.csv").read_text().count("\n") == len(stems) + 1
    assert (out / "figures" / "benchmark.png").stat().st_size > 10_000
    assert not (out / "figures" / "benchmark.svg").exists()  # only with --svg
    assert json.loads((out / "benchmark.json").read_text())["profile"] == "tiny"
    assert not [p for p in out.rglob(".*") if p.is_file()]  # no temporary file left
    # The experiment's reader takes the records too.
    assert len(load_records(out)) == len(stems)


def test_a_crash_is_recorded_and_the_benchmark_goes_on(bench: tuple[Path, str, int]) -> None:
    out, stdout, code = bench
    records = _records(out)
    for seed in SEEDS:
        crashed = records[(CRASHING, seed)]
        assert crashed.outcome is Outcome.CRASHED
        assert crashed.crash is not None
        assert CRASH_MESSAGE in crashed.crash.message
        assert crashed.crash.where.endswith("in offline_observations")
        assert "test_benchmark_cmds.py" in crashed.crash.where
        assert crashed.metrics.deliveries == 0
        trace = (out / "traces" / f"{CRASHING}-{seed}.jsonl").read_text()
        assert '"type":"task_sequence"' in trace  # the plan whose handling raised
        assert crashed.metrics.deliveries_planned == len(
            random_library(seed, profile=TINY_PROFILE).tasks
        )
        # The other schemes of the layout ran, before and after it.
        assert records[("active", seed)].outcome is not Outcome.CRASHED
        assert records[("oracle", seed)].outcome is not Outcome.CRASHED
    assert code == Outcome.CRASHED.exit_code
    listed = [line for line in stdout.splitlines() if line.startswith("seed ") and CRASHING in line]
    assert len(listed) == len(SEEDS)
    assert all("crashed" in line and CRASH_MESSAGE in line for line in listed)


def test_table_numbers_are_what_the_result_files_say(bench: tuple[Path, str, int]) -> None:
    out, stdout, _ = bench
    records = _records(out)
    table = (out / "table.txt").read_text()
    assert table.splitlines()[0].strip() in stdout  # the file holds what was printed
    rows = {
        line.split()[0]: line.split()
        for line in table.splitlines()
        if line.split()[:1] in ([s] for s in SCHEMES)
    }
    for scheme in SCHEMES:
        mine = [records[(scheme, seed)] for seed in SEEDS]
        cells = rows[scheme]
        ok = [
            seed
            for seed in SEEDS
            if records[(scheme, seed)].outcome is Outcome.SUCCEEDED
            and records[("oracle", seed)].outcome is Outcome.SUCCEEDED
        ]
        expected = []
        for attr in ("total_time_s", "path_length_m"):
            ratios = [
                getattr(records[(scheme, s)].metrics, attr)
                / getattr(records[("oracle", s)].metrics, attr)
                for s in ok
            ]
            if len(ratios) >= 2:
                mean = statistics.fmean(ratios)
                # t(0.975, 1 degree of freedom) = 12.7062; two layouts give one.
                half = 12.706204736 * statistics.stdev(ratios) / math.sqrt(len(ratios))
                expected += [f"{mean:.2f}", f"[{mean - half:.2f},", f"{mean + half:.2f}]"]
            elif ratios:
                expected.append(f"{ratios[0]:.2f}")
            else:
                expected.append("-")
        delivered = sum(r.metrics.deliveries for r in mine)
        planned = sum(r.metrics.deliveries_planned for r in mine)
        counts = [sum(r.outcome is o for r in mine) for o in Outcome]
        overruns = sum(r.metrics.deadline_overruns for r in mine)
        with_overruns = sum(r.metrics.deadline_overruns > 0 for r in mine)
        expected += [
            str(len(ok)),
            f"{delivered}/{planned}",
            f"({delivered / planned:.0%})",
            *map(str, counts),
            str(overruns),
            f"({with_overruns})",
        ]
        assert cells == [scheme, str(len(SEEDS)), *expected], scheme


def test_a_rerun_redoes_nothing(bench: tuple[Path, str, int], tmp_path: Path) -> None:
    out, _, code = bench
    before = {str(p): p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    before |= {str(p): p.stat().st_mtime_ns for p in (out / "traces").iterdir()}
    seen: list[tuple[RunKey, bool]] = []
    config = BenchmarkConfig(len(SEEDS), SEEDS[0], SCHEMES, TINY_PROFILE)
    records = run_benchmark(config, out, progress=lambda key, skipped: seen.append((key, skipped)))
    assert len(seen) == len(SEEDS) * len(SCHEMES) and all(skipped for _, skipped in seen)
    after = {str(p): p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    after |= {str(p): p.stat().st_mtime_ns for p in (out / "traces").iterdir()}
    assert after == before
    assert exit_code(records) == code
    # The command says so too, with the same exit code.
    assert runner.invoke(app, _args(out, jobs=1)).exit_code == code


def test_one_or_two_workers_write_the_same_bytes(
    bench: tuple[Path, str, int], tmp_path: Path
) -> None:
    out, _, _ = bench
    serial = tmp_path / "serial"
    runner.invoke(app, [*_args(serial, jobs=1), "--no-figures"])
    made = _files(out)
    assert _files(serial) == {k: v for k, v in made.items() if not k.startswith("figures")}


def test_a_missing_run_is_made_and_only_that(bench: tuple[Path, str, int], tmp_path: Path) -> None:
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(bench[0], out)
    lost = out / "runs" / f"active-{SEEDS[1]}.json"
    kept = bench[0] / "runs" / f"active-{SEEDS[1]}.json"
    lost.unlink()
    (out / "runs" / ".active-2.json.1234.tmp").write_text("half a file")
    seen: list[tuple[RunKey, bool]] = []
    config = BenchmarkConfig(len(SEEDS), SEEDS[0], SCHEMES, TINY_PROFILE)
    run_benchmark(config, out, progress=lambda key, skipped: seen.append((key, skipped)))
    assert [key for key, skipped in seen if not skipped] == [RunKey("active", SEEDS[1])]
    assert lost.read_bytes() == kept.read_bytes()
    assert not list((out / "runs").glob(".*.tmp"))


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--profile", "huge"], "--profile: unknown profile 'huge'"),
        (["--schemes", "active,bogus"], "--schemes: unknown scheme 'bogus'"),
    ],
)
def test_bad_options_give_one_line_and_exit_code_2(
    tmp_path: Path, extra: list[str], message: str
) -> None:
    result = runner.invoke(app, [*_args(tmp_path / "b", jobs=1), *extra])
    assert result.exit_code == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_an_output_folder_that_is_a_file_or_foreign_is_refused(tmp_path: Path) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("not a folder")
    result = runner.invoke(app, _args(a_file, jobs=1))
    assert result.exit_code == 2
    assert "is not a folder" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    result = runner.invoke(app, _args(foreign, jobs=1))
    assert result.exit_code == 2
    assert "not a benchmark folder" in result.stderr


def test_layouts_must_be_positive(tmp_path: Path) -> None:
    args = _args(tmp_path / "b", jobs=1)
    args[args.index("--layouts") + 1] = "0"
    assert runner.invoke(app, args).exit_code == 2


def _record(outcome: Outcome) -> BenchmarkRecord:
    scenario = random_library(1, profile=TINY_PROFILE)
    report = crash_report(RuntimeError("x"))
    record = crashed_record(scenario, "active", report, time_cap_s(scenario))
    metrics = msgspec.structs.replace(record.metrics, outcome=outcome.value)
    return msgspec.structs.replace(record, metrics=metrics, crash=None)


def test_exit_code_is_zero_only_without_stalls_and_crashes() -> None:
    ok, failed = _record(Outcome.SUCCEEDED), _record(Outcome.FAILED)
    capped, stalled = _record(Outcome.CAPPED), _record(Outcome.STALLED)
    crashed = _record(Outcome.CRASHED)
    assert exit_code([ok, failed]) == 0
    assert exit_code([ok, capped]) == 4
    assert exit_code([capped, stalled, ok]) == 3
    assert exit_code([capped, crashed, stalled]) == 5


def test_time_cap_grows_with_the_layout_within_its_bounds() -> None:
    caps = [time_cap_s(random_library(seed)) for seed in range(30)]
    assert min(caps) >= 1800.0 and max(caps) <= 10800.0
    assert len(set(caps)) > 2
    small = random_library(1, profile=TINY_PROFILE)
    assert time_cap_s(small) == 1800.0


@pytest.mark.parametrize(
    ("df", "expected"), [(1, 12.706204736), (2, 4.302652730), (9, 2.262157163), (49, 2.009575237)]
)
def test_t_quantile_matches_the_tables(df: int, expected: float) -> None:
    assert student_t_quantile(0.975, df) == pytest.approx(expected, abs=1e-8)
    assert student_t_quantile(0.025, df) == pytest.approx(-expected, abs=1e-8)


def test_t_quantile_matches_scipy() -> None:
    stats = pytest.importorskip("scipy.stats")
    for df in (1, 3, 7, 30, 200, 5000):
        for p in (0.6, 0.9, 0.975, 0.995):
            assert student_t_quantile(p, df) == pytest.approx(stats.t.ppf(p, df), rel=1e-9)


def test_mean_interval_of_one_value_has_no_bounds() -> None:
    one = MeanInterval.of([1.5])
    assert one == MeanInterval(1.5, None, None, 1)
    assert MeanInterval.of([]) is None
    two = MeanInterval.of([1.0, 3.0])
    assert two is not None and two.mean == 2.0
    assert two.high == pytest.approx(2.0 + 12.706204736 * math.sqrt(2.0) / math.sqrt(2.0))
