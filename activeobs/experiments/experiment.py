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

Each run file records its scheme, seed, the SHA-256 of the scenario it ran (as in
scenario.yaml) and the activeobs version. On resume a run is redone, and the caller told why,
when its file cannot be read or disagrees with its name or the folder's scenario, or when its
trace is missing or incomplete (no closing record, see `activeobs.runtime.trace`).

Worker processes (`jobs` > 1) die with the experiment: on Linux each asks the kernel for SIGKILL
when its parent dies (prctl PR_SET_PDEATHSIG), so even a SIGKILL of the experiment leaves no
worker writing results behind it.
"""

from __future__ import annotations

import csv
import ctypes
import hashlib
import io
import json
import math
import os
import signal
import statistics
import sys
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
    """What a run leaves on disk. `scheme`, `seed` and `scenario_sha256` say which run it is
    (empty in files of older versions, and in benchmark records, which this reads too)."""

    metrics: RunMetrics
    trajectory: tuple[tuple[float, float, float], ...]
    version: str
    scheme: str = ""
    seed: int = -1
    scenario_sha256: str = ""


@dataclass(frozen=True)
class RunKey:
    scheme: str
    seed: int

    @property
    def stem(self) -> str:
        return f"{spec_slug(self.scheme)}-{self.seed}"


ProgressCallback = Callable[[RunKey, bool], None]
"""Called once per run of the experiment, with `True` when the run was already on disk."""

RedoCallback = Callable[[RunKey, str], None]
"""Called for each run found on disk that is redone, with why (one line naming the file)."""


def scenario_sha256(scenario: Scenario) -> str:
    """The SHA-256 of the scenario as an experiment records it (scenario.yaml)."""
    return hashlib.sha256(dump_scenario(scenario).encode("utf-8")).hexdigest()


def scenario_is_random(scenario: Scenario) -> bool:
    """Whether seeds change anything: sensor noise, movers, faults or timing jitter."""
    return scenario.is_random()


def run_path(out_dir: Path, key: RunKey) -> Path:
    return out_dir / "runs" / f"{key.stem}.json"


def trace_path(out_dir: Path, key: RunKey) -> Path:
    return out_dir / "traces" / f"{key.stem}.jsonl"


def _run_and_save(
    scenario: Scenario, context: RunContext, key: RunKey, out_dir: Path, sha256: str
) -> None:
    from activeobs.experiments.run import run_scenario

    artifacts = run_scenario(scenario, key.scheme, seed=key.seed, context=context)
    write_bytes_atomic(trace_path(out_dir, key), artifacts.trace)
    record = RunRecord(
        artifacts.metrics, artifacts.trajectory, __version__, key.scheme, key.seed, sha256
    )
    # The run file is written last: its presence means the run is complete.
    write_bytes_atomic(run_path(out_dir, key), msgspec.json.encode(record))


@dataclass(frozen=True)
class _Worker:
    scenario: Scenario
    context: RunContext
    sha256: str


# The state of a pool worker process, set once by its initializer; never used by the parent.
_worker: _Worker | None = None

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent_pid: int) -> bool:
    """Have the kernel SIGKILL this process when its parent dies (Linux; elsewhere False).

    The signal is tied to the thread that forked us, the parent's main thread here (the pool
    starts its workers from `submit`). A parent already gone before the call is caught by
    comparing the parent's pid: we then exit at once."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        done = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent_pid:
        os._exit(1)
    return bool(done)


def _init_worker(scenario_json: bytes, sha256: str, parent_pid: int) -> None:
    """Die with the parent, then build the scenario's RunContext (viewpoints, domain, plan
    memo) once per worker, before its first run, so every later run of the worker reuses it."""
    from activeobs.experiments.run import RunContext

    global _worker
    die_with_parent(parent_pid)
    scenario = Scenario.model_validate_json(scenario_json)
    _worker = _Worker(scenario, RunContext.for_scenario(scenario), sha256)


def _run_in_worker(scheme: str, seed: int, out_dir: str) -> None:
    if _worker is None:
        raise RuntimeError("_run_in_worker outside a pool initialised by _init_worker")
    _run_and_save(
        _worker.scenario, _worker.context, RunKey(scheme, seed), Path(out_dir), _worker.sha256
    )


def load_record(path: Path) -> RunRecord:
    try:
        return msgspec.json.decode(path.read_bytes(), type=RunRecord)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ActiveObsError(f"{path}: not a run result ({exc})") from None
    except OSError as exc:
        raise ActiveObsError(f"{path}: cannot read: {exc.strerror}") from None


def load_records(out_dir: Path) -> list[RunRecord]:
    """Every finished run of an experiment folder, in file name order."""
    if out_dir.exists() and not out_dir.is_dir():
        raise ActiveObsError(f"{out_dir}: not a folder; expected an experiment folder")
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
    redo: RedoCallback | None = None,
) -> list[RunRecord]:
    """Run every scheme `runs` times with seeds scenario.seed, scenario.seed + 1, ...

    Runs already in `out_dir` are skipped, unless their files are unreadable, are another
    run's, or their trace is missing or incomplete: those are redone, each reported to `redo`.
    With `jobs` > 1 the runs go to that many worker processes; the files are the same bytes
    either way. Returns the records in scheme, seed order.
    """
    if runs < 1:
        raise ValueError(f"runs must be at least 1, got {runs}")
    out_dir.mkdir(parents=True, exist_ok=True)
    _claim_folder(scenario, out_dir)
    _remove_partial_files(out_dir)
    sha256 = scenario_sha256(scenario)
    keys = [RunKey(s, scenario.seed + i) for s in schemes for i in range(runs)]
    todo: list[RunKey] = []
    for key in keys:
        if not run_path(out_dir, key).is_file():
            todo.append(key)
            continue
        problem = stale_run(out_dir, key, sha256)
        if problem is None:
            if progress is not None:
                progress(key, True)
            continue
        # The run file first: if we stop now, the run is still seen as not done.
        run_path(out_dir, key).unlink(missing_ok=True)
        trace_path(out_dir, key).unlink(missing_ok=True)
        todo.append(key)
        if redo is not None:
            redo(key, problem)
    if jobs <= 1 or len(todo) <= 1:
        _run_serially(scenario, todo, out_dir, progress, sha256)
    else:
        _run_in_pool(scenario, todo, out_dir, min(jobs, len(todo)), progress, sha256)
    records = [load_record(run_path(out_dir, k)) for k in keys]
    write_text_atomic(out_dir / "summary.csv", summary_csv(records))
    return records


def stale_run(out_dir: Path, key: RunKey, sha256: str) -> str | None:
    """Why the finished run `key` on disk cannot be used (one line naming the file), or None
    when its run file is this run's and its trace is whole."""
    path = run_path(out_dir, key)
    try:
        record = load_record(path)
    except ActiveObsError as exc:
        return f"{exc}"
    if (record.scheme, record.seed) != (key.scheme, key.seed):
        if not record.scheme:
            return f"{path}: records no scheme, seed or scenario (an older activeobs wrote it)"
        return f"{path}: holds the result of {record.scheme} seed {record.seed}, not its own"
    if (record.metrics.scheme, record.metrics.seed) != (key.scheme, key.seed):
        return (
            f"{path}: its metrics are of {record.metrics.scheme} seed {record.metrics.seed}, "
            "not its own"
        )
    if record.scenario_sha256 != sha256:
        return f"{path}: holds a result of another scenario (its scenario hash differs)"
    if record.version != __version__:
        return f"{path}: written by activeobs {record.version}, this is {__version__}"
    return _trace_problem(trace_path(out_dir, key))


def _trace_problem(path: Path) -> str | None:
    """Why the trace at `path` is not whole, or None. Only its last line and its number of
    lines are read closely: enough to catch a missing, cut or emptied trace."""
    from activeobs.runtime.trace import TRACE_END_TOPIC, TraceEnd

    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return f"{path}: trace missing"
    except OSError as exc:
        return f"{path}: cannot read the trace: {exc.strerror}"
    lines = data.splitlines()
    try:
        last = json.loads(lines[-1]) if lines else None
        if not isinstance(last, dict) or last.get("topic") != TRACE_END_TOPIC:
            raise ValueError
        end = msgspec.convert(last.get("msg"), TraceEnd)
    except (ValueError, RecursionError, msgspec.ValidationError):
        return f"{path}: incomplete trace (no closing record)"
    if end.records != len(lines) - 1:
        return (
            f"{path}: incomplete trace (the closing record counts {end.records} record(s), the "
            f"file holds {len(lines) - 1})"
        )
    return None


def _run_serially(
    scenario: Scenario,
    todo: Sequence[RunKey],
    out_dir: Path,
    progress: ProgressCallback | None,
    sha256: str,
) -> None:
    if not todo:
        return
    from activeobs.experiments.run import RunContext

    context = RunContext.for_scenario(scenario)
    for key in todo:
        _run_and_save(scenario, context, key, out_dir, sha256)
        if progress is not None:
            progress(key, False)


def _run_in_pool(
    scenario: Scenario,
    todo: Sequence[RunKey],
    out_dir: Path,
    jobs: int,
    progress: ProgressCallback | None,
    sha256: str,
) -> None:
    # The platform's default start method (fork on Linux: workers inherit the imports, and a
    # script needs no __main__ guard). Forking is safe only while no other thread of the parent
    # holds a lock, so callers should not run threads meanwhile (the CLI's progress bar
    # refreshes from `progress`, without a thread).
    payload = scenario.model_dump_json(by_alias=True).encode()
    pool = ProcessPoolExecutor(
        max_workers=jobs, initializer=_init_worker, initargs=(payload, sha256, os.getpid())
    )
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
