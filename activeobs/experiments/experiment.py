"""The comparison experiment: several schemes, several seeded runs each, results on disk.

Layout of an output folder:
    runs/<scheme>-<seed>.json      metrics and trajectory of one run (written atomically)
    traces/<scheme>-<seed>.jsonl   its full trace
    summary.csv                    one row per run
    scenario.yaml, version.json    exactly what was run
    figures/                       made by `activeobs.viz.figures`

A finished run is never redone: rerunning with the same folder skips it, so an interrupted
experiment resumes where it stopped. A folder holds one scenario: reusing it for another is an
error rather than a silent mix of results.
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec

from activeobs import __version__
from activeobs.core.atomic import write_bytes_atomic, write_text_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.experiments.metrics import RunMetrics
from activeobs.runtime.outcome import Outcome
from activeobs.scenario import dump_scenario
from activeobs.scenario.schema import Scenario
from activeobs.schemes.options import spec_slug

if TYPE_CHECKING:
    # Imported lazily below: the run machinery (agents, planner) is not needed to read results.
    from activeobs.experiments.run import RunContext


class RunRecord(msgspec.Struct, frozen=True):
    """What a run leaves on disk."""

    metrics: RunMetrics
    trajectory: tuple[tuple[float, float, float], ...]
    version: str


@dataclass(frozen=True)
class RunKey:
    scheme: str
    seed: int

    @property
    def stem(self) -> str:
        return f"{spec_slug(self.scheme)}-{self.seed}"


ProgressCallback = Callable[[RunKey, bool], None]
"""Called once per run of the experiment, with `True` when the run was already on disk."""


def scenario_is_random(scenario: Scenario) -> bool:
    """Whether seeds change anything: sensor noise, movers, faults or timing jitter."""
    return scenario.is_random()


def run_path(out_dir: Path, key: RunKey) -> Path:
    return out_dir / "runs" / f"{key.stem}.json"


def trace_path(out_dir: Path, key: RunKey) -> Path:
    return out_dir / "traces" / f"{key.stem}.jsonl"


def _run_and_save(scenario: Scenario, context: RunContext, key: RunKey, out_dir: Path) -> None:
    from activeobs.experiments.run import run_scenario

    artifacts = run_scenario(scenario, key.scheme, seed=key.seed, context=context)
    write_bytes_atomic(trace_path(out_dir, key), artifacts.trace)
    record = RunRecord(artifacts.metrics, artifacts.trajectory, __version__)
    # The run file is written last: its presence means the run is complete.
    write_bytes_atomic(run_path(out_dir, key), msgspec.json.encode(record))


@dataclass(frozen=True)
class _Worker:
    scenario: Scenario
    context: RunContext


# The state of a pool worker process, set once by its initializer; never used by the parent.
_worker: _Worker | None = None


def _init_worker(scenario_json: bytes) -> None:
    """Build the scenario's RunContext (viewpoints, domain, plan memo) once per worker, before
    its first run, so every later run of the worker reuses it."""
    from activeobs.experiments.run import RunContext

    global _worker
    scenario = Scenario.model_validate_json(scenario_json)
    _worker = _Worker(scenario, RunContext.for_scenario(scenario))


def _run_in_worker(scheme: str, seed: int, out_dir: str) -> None:
    if _worker is None:
        raise RuntimeError("_run_in_worker outside a pool initialised by _init_worker")
    _run_and_save(_worker.scenario, _worker.context, RunKey(scheme, seed), Path(out_dir))


def load_record(path: Path) -> RunRecord:
    try:
        return msgspec.json.decode(path.read_bytes(), type=RunRecord)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ActiveObsError(f"{path}: not a run result ({exc})") from None


def load_records(out_dir: Path) -> list[RunRecord]:
    """Every finished run of an experiment folder, in file name order."""
    if not out_dir.is_dir():
        raise ActiveObsError(f"{out_dir}: no such folder")
    runs = out_dir / "runs"
    if not runs.is_dir():
        raise ActiveObsError(f"{out_dir}: no runs/ folder; is this an experiment folder?")
    return [load_record(p) for p in sorted(runs.glob("*.json"))]


def run_experiment(
    scenario: Scenario,
    schemes: Sequence[str],
    *,
    runs: int,
    out_dir: Path,
    jobs: int = 1,
    progress: ProgressCallback | None = None,
) -> list[RunRecord]:
    """Run every scheme `runs` times with seeds scenario.seed, scenario.seed + 1, ...

    Runs already in `out_dir` are skipped. With `jobs` > 1 the runs go to that many worker
    processes; the files are the same bytes either way. Returns the records in scheme, seed order.
    """
    if runs < 1:
        raise ValueError(f"runs must be at least 1, got {runs}")
    out_dir.mkdir(parents=True, exist_ok=True)
    _claim_folder(scenario, out_dir)
    _remove_partial_files(out_dir)
    keys = [RunKey(s, scenario.seed + i) for s in schemes for i in range(runs)]
    todo = [k for k in keys if not run_path(out_dir, k).is_file()]
    if progress is not None:
        for key in keys:
            if key not in todo:
                progress(key, True)
    if jobs <= 1 or len(todo) <= 1:
        _run_serially(scenario, todo, out_dir, progress)
    else:
        _run_in_pool(scenario, todo, out_dir, min(jobs, len(todo)), progress)
    records = [load_record(run_path(out_dir, k)) for k in keys]
    write_text_atomic(out_dir / "summary.csv", summary_csv(records))
    return records


def _run_serially(
    scenario: Scenario, todo: Sequence[RunKey], out_dir: Path, progress: ProgressCallback | None
) -> None:
    if not todo:
        return
    from activeobs.experiments.run import RunContext

    context = RunContext.for_scenario(scenario)
    for key in todo:
        _run_and_save(scenario, context, key, out_dir)
        if progress is not None:
            progress(key, False)


def _run_in_pool(
    scenario: Scenario,
    todo: Sequence[RunKey],
    out_dir: Path,
    jobs: int,
    progress: ProgressCallback | None,
) -> None:
    # The platform's default start method (fork on Linux: workers inherit the imports, and a
    # script needs no __main__ guard). Forking is safe only while no other thread of the parent
    # holds a lock, so callers should not run threads meanwhile (the CLI's progress bar
    # refreshes from `progress`, without a thread).
    payload = scenario.model_dump_json(by_alias=True).encode()
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker, initargs=(payload,))
    try:
        futures: dict[Future[None], RunKey] = {
            pool.submit(_run_in_worker, key.scheme, key.seed, str(out_dir)): key for key in todo
        }
        for future in as_completed(futures):
            future.result()
            if progress is not None:
                progress(futures[future], False)
    except BaseException:
        # A failed or interrupted experiment stops at once; finished runs stay on disk.
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _claim_folder(scenario: Scenario, out_dir: Path) -> None:
    """Record the scenario and version in `out_dir`, or check they match what is there."""
    scenario_text = dump_scenario(scenario)
    version_text = json.dumps({"activeobs": __version__}, indent=2) + "\n"
    for name, text, what in (
        ("scenario.yaml", scenario_text, f"scenario {scenario.name!r}"),
        ("version.json", version_text, f"activeobs {__version__}"),
    ):
        existing = out_dir / name
        if existing.is_file() and existing.read_text(encoding="utf-8") != text:
            raise ActiveObsError(
                f"{out_dir}: holds results of another experiment ({existing} differs from "
                f"{what}); choose another output folder or delete this one"
            )
    write_text_atomic(out_dir / "scenario.yaml", scenario_text)
    write_text_atomic(out_dir / "version.json", version_text)


def _remove_partial_files(out_dir: Path) -> None:
    """Delete temporary files an interrupted experiment left behind (see core.atomic). One
    experiment at a time may use a folder."""
    for folder in (out_dir, out_dir / "runs", out_dir / "traces"):
        if folder.is_dir():
            for leftover in folder.glob(".*.tmp"):
                leftover.unlink(missing_ok=True)


def varying_schemes(records: Sequence[RunRecord]) -> list[str]:
    """Schemes whose runs differ in anything but the seed (metrics or trajectory)."""
    seen: dict[str, set[bytes]] = {}
    for rec in records:
        same_seed = msgspec.structs.replace(rec.metrics, seed=0)
        encoded = msgspec.json.encode((same_seed, rec.trajectory))
        seen.setdefault(rec.metrics.scheme, set()).add(encoded)
    return sorted(scheme for scheme, variants in seen.items() if len(variants) > 1)


CSV_FIELDS = (
    "scheme",
    "seed",
    "outcome",
    "success",
    "deliveries",
    "path_length_m",
    "total_time_s",
    "task_time_s",
    "verify_time_s",
    "search_time_s",
    "failed_task_behaviors",
    "verify_runs",
    "search_runs",
    "replans",
    "deadline_overruns",
    "messages",
)


def worst_outcome(records: Sequence[RunRecord]) -> Outcome:
    """The outcome that says most about a batch: a crash over a stall over a cap over a
    failure over success."""
    order = (Outcome.CRASHED, Outcome.STALLED, Outcome.CAPPED, Outcome.FAILED)
    seen = {Outcome(r.metrics.outcome) for r in records}
    return next((o for o in order if o in seen), Outcome.SUCCEEDED)


def summary_csv(records: Sequence[RunRecord]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_FIELDS)
    for rec in records:
        m = rec.metrics
        writer.writerow(
            [
                m.scheme,
                m.seed,
                m.outcome,
                int(m.success),
                m.deliveries,
                f"{m.path_length_m:.3f}",
                f"{m.total_time_s:.3f}",
                f"{m.task_time_s:.3f}",
                f"{m.verify_time_s:.3f}",
                f"{m.search_time_s:.3f}",
                m.failed_task_behaviors,
                m.observations.get("verify", 0),
                m.observations.get("search", 0),
                m.replans,
                m.deadline_overruns,
                m.messages,
            ]
        )
    return buffer.getvalue()


@dataclass(frozen=True)
class SchemeSummary:
    scheme: str
    runs: int
    success_rate: float
    path_mean_m: float
    path_sd_m: float
    time_mean_s: float
    time_sd_s: float
    path_ratio_to_oracle: float | None
    time_ratio_to_oracle: float | None
    failed_mean: float
    observations_mean: float
    overruns: int


def _sd(values: list[float]) -> float:
    return statistics.stdev(values) if len(values) > 1 else 0.0


def summarize(records: Sequence[RunRecord]) -> list[SchemeSummary]:
    by_scheme: dict[str, list[RunMetrics]] = {}
    for rec in records:
        by_scheme.setdefault(rec.metrics.scheme, []).append(rec.metrics)
    oracle = by_scheme.get("oracle")
    oracle_path = statistics.fmean(m.path_length_m for m in oracle) if oracle else None
    oracle_time = statistics.fmean(m.total_time_s for m in oracle) if oracle else None
    out: list[SchemeSummary] = []
    for scheme, ms in by_scheme.items():
        paths = [m.path_length_m for m in ms]
        times = [m.total_time_s for m in ms]
        path_mean, time_mean = statistics.fmean(paths), statistics.fmean(times)
        out.append(
            SchemeSummary(
                scheme=scheme,
                runs=len(ms),
                success_rate=sum(m.success for m in ms) / len(ms),
                path_mean_m=path_mean,
                path_sd_m=_sd(paths),
                time_mean_s=time_mean,
                time_sd_s=_sd(times),
                path_ratio_to_oracle=path_mean / oracle_path if oracle_path else None,
                time_ratio_to_oracle=time_mean / oracle_time if oracle_time else None,
                failed_mean=statistics.fmean(m.failed_task_behaviors for m in ms),
                observations_mean=statistics.fmean(sum(m.observations.values()) for m in ms),
                overruns=sum(m.deadline_overruns for m in ms),
            )
        )
    return out


def ratio(summaries: Sequence[SchemeSummary], a: str, b: str, what: str) -> float | None:
    found = {s.scheme: s for s in summaries}
    if a not in found or b not in found:
        return None
    num = found[a].path_mean_m if what == "path" else found[a].time_mean_s
    den = found[b].path_mean_m if what == "path" else found[b].time_mean_s
    return num / den if den and not math.isclose(den, 0.0) else None
