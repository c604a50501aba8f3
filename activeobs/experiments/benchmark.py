"""The randomized benchmark: every scheme on many random libraries, results on disk.

Layout of an output folder:
    benchmark.json                 the generator profile and activeobs version of the folder
    layouts/<seed>.yaml            the scenario of each layout (`random_library(seed)`)
    runs/<scheme>-<seed>.json      metrics and trajectory of one run, or its crash (atomic)
    traces/<scheme>-<seed>.jsonl   its full trace (none for a crashed run)
    summary.csv                    one row per run
    table.txt                      the comparison table and every run that did not succeed
    figures/benchmark.{png,svg}    made by `activeobs.viz.benchmark_figure`

A run file holds a `BenchmarkRecord`, a superset of the experiment's `RunRecord` (which reads it
too). A run that raises is a crash: its record says which exception, where and with what message,
and the benchmark goes on. A finished run, crashed or not, is never redone: rerunning with the
same folder resumes. Each layout runs in one worker with its own `RunContext`, shared by the
schemes of that layout, so the files are the same bytes whatever the number of workers.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import statistics
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec

import activeobs
from activeobs import __version__
from activeobs.core.atomic import write_bytes_atomic, write_text_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.experiments.experiment import RunKey, die_with_parent, run_path, trace_path
from activeobs.experiments.metrics import RunMetrics
from activeobs.experiments.random_worlds import DEFAULT_PROFILE, WorldProfile, random_library
from activeobs.runtime.outcome import Outcome
from activeobs.scenario import dump_scenario
from activeobs.scenario.schema import Scenario

if TYPE_CHECKING:
    from activeobs.experiments.run import RunContext

DEFAULT_SCHEMES = ("active", "reactive", "accompanying", "oracle")
REFERENCE_SCHEME = "oracle"

MIN_TIME_CAP_S = 1800.0
MAX_TIME_CAP_S = 10800.0


class CrashReport(msgspec.Struct, frozen=True):
    """An exception that ended a run: its type, message and the frames it came through."""

    exception: str
    message: str
    where: str  # the innermost frame: path:line in function
    traceback: tuple[str, ...]  # frames, outermost first; paths relative to the checkout


class BenchmarkRecord(msgspec.Struct, frozen=True):
    """What a benchmark run leaves on disk (readable as an experiment's RunRecord too)."""

    metrics: RunMetrics
    trajectory: tuple[tuple[float, float, float], ...]
    version: str
    layout_seed: int
    time_cap_s: float
    crash: CrashReport | None = None

    @property
    def outcome(self) -> Outcome:
        return Outcome(self.metrics.outcome)


@dataclass(frozen=True)
class BenchmarkConfig:
    """Which layouts (seeds `first_seed` ... `first_seed + layouts - 1`) and schemes to run."""

    layouts: int
    first_seed: int = 1
    schemes: tuple[str, ...] = DEFAULT_SCHEMES
    profile: WorldProfile = DEFAULT_PROFILE

    def __post_init__(self) -> None:
        if self.layouts < 1:
            raise ValueError(f"layouts must be at least 1, got {self.layouts}")
        if self.first_seed < 0:
            raise ValueError(f"first_seed must be >= 0, got {self.first_seed}")
        if not self.schemes or len(set(self.schemes)) != len(self.schemes):
            raise ValueError(f"schemes must be distinct and not empty, got {self.schemes}")

    @property
    def seeds(self) -> range:
        return range(self.first_seed, self.first_seed + self.layouts)

    def run_keys(self) -> list[RunKey]:
        return [RunKey(scheme, seed) for seed in self.seeds for scheme in self.schemes]


ProgressCallback = Callable[[RunKey, bool], None]
"""Called once per run, with `True` when the run was already on disk."""


def layout_path(out_dir: Path, seed: int) -> Path:
    return out_dir / "layouts" / f"{seed}.yaml"


def time_cap_s(scenario: Scenario) -> float:
    """The virtual-time cap of one run on `scenario`: a stall ends there instead of never.

    Three times a generous estimate of the mission: each task drives twice across the room the
    long way (width + height), fetches and places, and searches every shelf once; rounded up
    to 10 minutes and kept within 30 minutes and 3 hours. Virtual time is cheap, but a stalled
    run still ticks every `tick_s` until the cap.
    """
    room = scenario.world.room
    across_s = (room.width_m + room.height_m) / scenario.robot.linear_speed_mps
    # The scenario's durations: its task behaviors' work, and a scan (search or verify).
    durations = dict(scenario.durations_s)
    scan_s = max(durations.pop("search", 8.0), durations.pop("verify", 8.0))
    per_task_s = 2.0 * across_s + (sum(durations.values()) or 60.0)
    # A search looks first where objects lie at the start (the shelves of a library).
    start_types = {scenario.world.place_named(o.at).type for o in scenario.objects}
    searched = [p for p in scenario.world.places if p.type in start_types]
    search_s = len(searched) * (across_s / 2.0 + scan_s)
    estimate_s = len(scenario.tasks) * (per_task_s + search_s)
    cap_s = math.ceil(3.0 * estimate_s / 600.0) * 600.0
    return min(MAX_TIME_CAP_S, max(MIN_TIME_CAP_S, cap_s))


# --- running ------------------------------------------------------------------------------------

_PACKAGE_ROOT = Path(activeobs.__file__).resolve().parent.parent


def _frame_text(frame: traceback.FrameSummary) -> str:
    path = Path(frame.filename)
    try:
        shown = str(path.resolve().relative_to(_PACKAGE_ROOT))
    except ValueError:
        shown = path.name  # outside the checkout: the file name is stable, its folder is not
    return f"{shown}:{frame.lineno} in {frame.name}"


def crash_report(exc: BaseException) -> CrashReport:
    """The exception, the frames it came through, and those of what it wraps (an agent's
    DeliveryError wraps the exception its handler raised): `where` is the innermost frame of
    the innermost exception, where the bug is."""
    texts: list[str] = []
    current: BaseException | None = exc
    depth = 0
    while current is not None and depth < 8:
        prefix = "" if depth == 0 else f"cause {depth}: {type(current).__name__}: "
        texts += [prefix + _frame_text(f) for f in traceback.extract_tb(current.__traceback__)]
        current = current.__cause__ or current.__context__
        depth += 1
    where = texts[-1].rpartition(": ")[2] if texts else "?"
    return CrashReport(type(exc).__name__, str(exc), where, tuple(texts))


def crashed_record(
    scenario: Scenario, scheme: str, report: CrashReport, cap_s: float
) -> BenchmarkRecord:
    """The record of a run that raised before it could be measured."""
    metrics = RunMetrics(
        scheme=scheme,
        seed=scenario.seed,
        success=False,
        deliveries=0,
        deliveries_planned=len(scenario.tasks),
        path_length_m=0.0,
        total_time_s=0.0,
        task_time_s=0.0,
        verify_time_s=0.0,
        search_time_s=0.0,
        failed_task_behaviors=0,
        observations={},
        replans=0,
        deadline_overruns=0,
        messages=0,
        steps=(),
        reason=f"crashed: {report.exception}: {report.message}",
        outcome=Outcome.CRASHED.value,
    )
    return BenchmarkRecord(metrics, (), __version__, scenario.seed, cap_s, report)


def _save(out_dir: Path, key: RunKey, record: BenchmarkRecord, trace: bytes | None) -> None:
    if trace is not None:
        write_bytes_atomic(trace_path(out_dir, key), trace)
    # The run file is written last: its presence means the run is complete.
    write_bytes_atomic(run_path(out_dir, key), msgspec.json.encode(record))


def run_one(scenario: Scenario, scheme: str, context: RunContext, out_dir: Path) -> BenchmarkRecord:
    """Run `scheme` on one layout and save it; an exception becomes a crashed record.

    The run first lets exceptions through, for the crash report's frames; a run that raised is
    then run again (the same seed: the same crash) with `run_scenario` recording the crash, for
    the trace up to it.
    """
    from activeobs.experiments.run import run_scenario

    key = RunKey(scheme, scenario.seed)
    cap_s = time_cap_s(scenario)
    try:
        artifacts = run_scenario(
            scenario,
            scheme,
            seed=scenario.seed,
            context=context,
            max_time_s=cap_s,
            record_crash=False,
        )
    except Exception as exc:  # a crash is a result here, not the end of the benchmark
        report = crash_report(exc)
    else:
        record = BenchmarkRecord(
            artifacts.metrics, artifacts.trajectory, __version__, scenario.seed, cap_s
        )
        _save(out_dir, key, record, artifacts.trace)
        return record
    trace: bytes | None = None
    record = crashed_record(scenario, scheme, report, cap_s)
    try:
        again = run_scenario(
            scenario, scheme, seed=scenario.seed, context=context, max_time_s=cap_s
        )
    except Exception:  # raised outside the agents: no trace to keep
        again = None
    if again is not None and again.metrics.outcome == Outcome.CRASHED.value:
        trace = again.trace
        record = BenchmarkRecord(
            again.metrics, again.trajectory, __version__, scenario.seed, cap_s, report
        )
    _save(out_dir, key, record, trace)
    return record


def run_layout(scenario: Scenario, schemes: Sequence[str], out_dir: Path) -> None:
    """Every scheme in `schemes` on one layout, sharing one RunContext."""
    from activeobs.experiments.run import RunContext

    try:
        context = RunContext.for_scenario(scenario)
    except Exception as exc:  # the layout's map or domain: every scheme of it crashed
        report = crash_report(exc)
        for scheme in schemes:
            record = crashed_record(scenario, scheme, report, time_cap_s(scenario))
            _save(out_dir, RunKey(scheme, scenario.seed), record, None)
        return
    for scheme in schemes:
        run_one(scenario, scheme, context, out_dir)


def _run_layout_in_worker(scenario_json: bytes, schemes: tuple[str, ...], out_dir: str) -> None:
    run_layout(Scenario.model_validate_json(scenario_json), schemes, Path(out_dir))


def load_benchmark_record(path: Path) -> BenchmarkRecord:
    try:
        return msgspec.json.decode(path.read_bytes(), type=BenchmarkRecord)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ActiveObsError(f"{path}: not a benchmark run result ({exc})") from None


def run_benchmark(
    config: BenchmarkConfig,
    out_dir: Path,
    *,
    jobs: int = 1,
    progress: ProgressCallback | None = None,
) -> list[BenchmarkRecord]:
    """Run every scheme of `config` on each of its layouts; return the records in seed, scheme
    order. Runs already in `out_dir` are skipped; with `jobs` > 1 layouts go to that many
    worker processes (the files are the same bytes either way)."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if out_dir.exists() and not out_dir.is_dir():
        raise ActiveObsError(f"{out_dir}: exists and is not a folder; choose an output folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    _claim_folder(config, out_dir)
    _remove_partial_files(out_dir)
    layouts = {seed: random_library(seed, profile=config.profile) for seed in config.seeds}
    for seed, scenario in layouts.items():
        _claim_layout(out_dir, seed, scenario)
    todo: dict[int, tuple[str, ...]] = {}
    for key in config.run_keys():
        if run_path(out_dir, key).is_file():
            if progress is not None:
                progress(key, True)
        else:
            todo.setdefault(key.seed, ())
            todo[key.seed] += (key.scheme,)
    if jobs <= 1 or len(todo) <= 1:
        for seed, schemes in todo.items():
            run_layout(layouts[seed], schemes, out_dir)
            _report(progress, seed, schemes)
    else:
        _run_in_pool(layouts, todo, out_dir, min(jobs, len(todo)), progress)
    records = [load_benchmark_record(run_path(out_dir, key)) for key in config.run_keys()]
    write_text_atomic(out_dir / "summary.csv", summary_csv(records))
    return records


def _report(progress: ProgressCallback | None, seed: int, schemes: Sequence[str]) -> None:
    if progress is not None:
        for scheme in schemes:
            progress(RunKey(scheme, seed), False)


def _run_in_pool(
    layouts: dict[int, Scenario],
    todo: dict[int, tuple[str, ...]],
    out_dir: Path,
    jobs: int,
    progress: ProgressCallback | None,
) -> None:
    # As in experiment._run_in_pool: the platform's start method (fork on Linux), so callers
    # should run no other thread meanwhile. Workers die with us, even on SIGKILL.
    pool = ProcessPoolExecutor(
        max_workers=jobs, initializer=die_with_parent, initargs=(os.getpid(),)
    )
    try:
        futures: dict[Future[None], int] = {
            pool.submit(
                _run_layout_in_worker,
                layouts[seed].model_dump_json(by_alias=True).encode(),
                schemes,
                str(out_dir),
            ): seed
            for seed, schemes in todo.items()
        }
        for future in as_completed(futures):
            future.result()
            seed = futures[future]
            _report(progress, seed, todo[seed])
    except BaseException:
        # An interrupted benchmark stops at once; finished runs stay on disk.
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _claim_folder(config: BenchmarkConfig, out_dir: Path) -> None:
    """Record the generator profile and version in `out_dir`, or check they match."""
    text = json.dumps({"activeobs": __version__, "profile": config.profile.name}, indent=2)
    text += "\n"
    existing = out_dir / "benchmark.json"
    if existing.is_file() and existing.read_text(encoding="utf-8") != text:
        raise ActiveObsError(
            f"{out_dir}: holds results of another benchmark ({existing} differs: profile "
            f"{config.profile.name!r}, activeobs {__version__}); choose another output folder"
        )
    if not existing.is_file() and any(out_dir.iterdir()):
        raise ActiveObsError(
            f"{out_dir}: not empty and not a benchmark folder (no benchmark.json); choose "
            "another output folder"
        )
    write_text_atomic(existing, text)


def _claim_layout(out_dir: Path, seed: int, scenario: Scenario) -> None:
    text = dump_scenario(scenario)
    path = layout_path(out_dir, seed)
    if path.is_file():
        if path.read_text(encoding="utf-8") != text:
            raise ActiveObsError(
                f"{path}: differs from the layout the generator now draws for seed {seed} "
                "(the generator changed); choose another output folder"
            )
        return
    write_text_atomic(path, text)


def _remove_partial_files(out_dir: Path) -> None:
    """Temporary files an interrupted benchmark left behind (see core.atomic)."""
    for folder in (out_dir, out_dir / "runs", out_dir / "traces", out_dir / "layouts"):
        if folder.is_dir():
            for leftover in folder.glob(".*.tmp"):
                leftover.unlink(missing_ok=True)


# --- summary ------------------------------------------------------------------------------------

CSV_FIELDS = (
    "seed",
    "scheme",
    "outcome",
    "deliveries",
    "deliveries_planned",
    "path_length_m",
    "total_time_s",
    "time_cap_s",
    "deadline_overruns",
    "failed_task_behaviors",
    "verify_runs",
    "search_runs",
    "replans",
    "messages",
    "reason",
)


def summary_csv(records: Sequence[BenchmarkRecord]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_FIELDS)
    for rec in records:
        m = rec.metrics
        writer.writerow(
            [
                rec.layout_seed,
                m.scheme,
                m.outcome,
                m.deliveries,
                m.deliveries_planned,
                f"{m.path_length_m:.3f}",
                f"{m.total_time_s:.3f}",
                f"{rec.time_cap_s:.0f}",
                m.deadline_overruns,
                m.failed_task_behaviors,
                m.observations.get("verify", 0),
                m.observations.get("search", 0),
                m.replans,
                m.messages,
                m.reason,
            ]
        )
    return buffer.getvalue()


def student_t_quantile(p: float, df: int) -> float:
    """The `p` quantile of Student's t distribution with `df` degrees of freedom.

    By bisection on the distribution function, written with the regularized incomplete beta
    function (continued fraction); exact to ~1e-9, which is all a confidence interval needs.
    """
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must be in (0, 1), got {p}")
    if df < 1:
        raise ValueError(f"df must be at least 1, got {df}")
    if p < 0.5:
        return -student_t_quantile(1.0 - p, df)
    low, high = 0.0, 1.0
    while _t_cdf(high, df) < p:
        high *= 2.0
    for _ in range(200):
        mid = (low + high) / 2.0
        if _t_cdf(mid, df) < p:
            low = mid
        else:
            high = mid
        if high - low < 1e-12:
            break
    return (low + high) / 2.0


def _t_cdf(t: float, df: int) -> float:
    x = df / (df + t * t)
    tail = 0.5 * _betainc(df / 2.0, 0.5, x)
    return 1.0 - tail if t >= 0.0 else tail


def _betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
    front = math.exp(log_front + a * math.log(x) + b * math.log1p(-x))
    # The continued fraction converges fast for x < (a + 1) / (a + b + 2); use symmetry else.
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(a, b, x) / a
    return 1.0 - front * _beta_fraction(b, a, 1.0 - x) / b


def _beta_fraction(a: float, b: float, x: float) -> float:
    """Lentz's evaluation of the continued fraction of I_x(a, b) (Numerical Recipes, betacf)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    result = d
    for m in range(1, 300):
        for numerator in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            result *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return result


@dataclass(frozen=True)
class MeanInterval:
    """The mean of `n` values with a two-sided 95 % t-interval (None for fewer than 2)."""

    mean: float
    low: float | None
    high: float | None
    n: int

    @classmethod
    def of(cls, values: Sequence[float], confidence: float = 0.95) -> MeanInterval | None:
        """The t-interval of the mean: mean ± t(1 - (1 - confidence) / 2, n - 1) * sd / sqrt(n),
        with sd the sample standard deviation. Assumes the values are independent (one per
        layout); for n >= 2 only."""
        if not values:
            return None
        mean = statistics.fmean(values)
        n = len(values)
        if n < 2:
            return cls(mean, None, None, n)
        half = student_t_quantile(1.0 - (1.0 - confidence) / 2.0, n - 1)
        half *= statistics.stdev(values) / math.sqrt(n)
        return cls(mean, mean - half, mean + half, n)


@dataclass(frozen=True)
class SchemeResult:
    """One row of the benchmark table.

    Ratios are per layout, the scheme's total time (path length) over the oracle's on the same
    layout, taken over the layouts where both runs succeeded (a stalled run's time is the cap,
    not a time); `time_ratio.n` says how many. Outcome counts cover every run.
    """

    scheme: str
    runs: int
    time_ratio: MeanInterval | None
    path_ratio: MeanInterval | None
    delivered: int
    planned: int
    outcomes: dict[Outcome, int] = field(default_factory=dict)
    overruns: int = 0
    runs_with_overruns: int = 0

    def count(self, outcome: Outcome) -> int:
        return self.outcomes.get(outcome, 0)

    @property
    def delivered_share(self) -> float:
        return self.delivered / self.planned if self.planned else 1.0


def per_layout_ratios(
    records: Sequence[BenchmarkRecord], scheme: str, what: str, reference: str = REFERENCE_SCHEME
) -> dict[int, float]:
    """Layout seed -> the scheme's `what` ("time" or "path") over the reference's, where both
    succeeded."""
    attr = {"time": "total_time_s", "path": "path_length_m"}[what]
    by_key = {(r.metrics.scheme, r.layout_seed): r for r in records}
    ratios: dict[int, float] = {}
    for (name, seed), rec in sorted(by_key.items(), key=lambda kv: kv[0][1]):
        if name != scheme:
            continue
        ref = by_key.get((reference, seed))
        if ref is None or rec.outcome is not Outcome.SUCCEEDED:
            continue
        if ref.outcome is not Outcome.SUCCEEDED:
            continue
        denominator = float(getattr(ref.metrics, attr))
        if denominator > 0.0:
            ratios[seed] = float(getattr(rec.metrics, attr)) / denominator
    return ratios


def summarize_benchmark(records: Sequence[BenchmarkRecord]) -> list[SchemeResult]:
    """One row per scheme, in the order schemes first appear in `records`."""
    schemes = list(dict.fromkeys(r.metrics.scheme for r in records))
    rows: list[SchemeResult] = []
    for scheme in schemes:
        mine = [r for r in records if r.metrics.scheme == scheme]
        outcomes = {o: sum(r.outcome is o for r in mine) for o in Outcome}
        rows.append(
            SchemeResult(
                scheme=scheme,
                runs=len(mine),
                time_ratio=MeanInterval.of(
                    list(per_layout_ratios(records, scheme, "time").values())
                ),
                path_ratio=MeanInterval.of(
                    list(per_layout_ratios(records, scheme, "path").values())
                ),
                delivered=sum(r.metrics.deliveries for r in mine),
                planned=sum(r.metrics.deliveries_planned for r in mine),
                outcomes=outcomes,
                overruns=sum(r.metrics.deadline_overruns for r in mine),
                runs_with_overruns=sum(r.metrics.deadline_overruns > 0 for r in mine),
            )
        )
    return rows


def not_succeeded(records: Sequence[BenchmarkRecord]) -> list[BenchmarkRecord]:
    """Every run that did not succeed, by seed then scheme."""
    return [r for r in records if r.outcome is not Outcome.SUCCEEDED]


def exit_code(records: Sequence[BenchmarkRecord]) -> int:
    """0 when every run finished (succeeded, or failed with its reasons); otherwise the exit
    code of the worst outcome: crashed 5, stalled 3, capped (still working at the time cap,
    a stall the watchdog did not name) 4."""
    outcomes = {r.outcome for r in records}
    for worst in (Outcome.CRASHED, Outcome.STALLED, Outcome.CAPPED):
        if worst in outcomes:
            return worst.exit_code
    return 0
