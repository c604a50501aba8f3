"""The comparison experiment: several schemes, several seeded runs each, results on disk.

Layout of an output folder:
    runs/<scheme>-<seed>.json      metrics and trajectory of one run (written atomically)
    traces/<scheme>-<seed>.jsonl   its full trace
    summary.csv                    one row per run
    scenario.yaml, version.json    exactly what was run
    figures/                       made by `activeobs.viz.figures`

A finished run is never redone: rerunning with the same folder skips it, so an interrupted
experiment resumes where it stopped.
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import msgspec

from activeobs import __version__
from activeobs.core.atomic import write_bytes_atomic, write_text_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.experiments.metrics import RunMetrics
from activeobs.experiments.run import RunContext
from activeobs.scenario import dump_scenario
from activeobs.scenario.schema import Scenario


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
        return f"{self.scheme}-{self.seed}"


def scenario_is_random(scenario: Scenario) -> bool:
    """Whether seeds change anything: sensor noise, stochastic readers or timing jitter."""
    return (
        scenario.camera.miss_probability > 0.0
        or scenario.camera.false_positive_rate > 0.0
        or scenario.readers.stochastic.rate_per_s > 0.0
        or scenario.durations.jitter_fraction > 0.0
    )


def _run_one(scenario_json: bytes, scheme: str, seed: int, out_dir: str) -> RunMetrics:
    """Runs in a worker process: everything it needs arrives as plain data."""
    from activeobs.experiments.run import run_scenario

    scenario = Scenario.model_validate_json(scenario_json)
    artifacts = run_scenario(scenario, scheme, seed=seed, context=_context(scenario_json))
    key = RunKey(scheme, seed)
    out = Path(out_dir)
    write_bytes_atomic(out / "traces" / f"{key.stem}.jsonl", artifacts.trace)
    record = RunRecord(artifacts.metrics, artifacts.trajectory, __version__)
    # The run file is written last: its presence means the run is complete.
    write_bytes_atomic(out / "runs" / f"{key.stem}.json", msgspec.json.encode(record))
    return artifacts.metrics


_CONTEXTS: dict[bytes, RunContext] = {}


def _context(scenario_json: bytes) -> RunContext:
    """Viewpoints, the domain and the plan memo serve every run of a scenario: build them
    once per worker process."""
    cached = _CONTEXTS.get(scenario_json)
    if cached is None:
        cached = RunContext.for_scenario(Scenario.model_validate_json(scenario_json))
        _CONTEXTS.clear()
        _CONTEXTS[scenario_json] = cached
    return cached


def load_record(path: Path) -> RunRecord:
    try:
        return msgspec.json.decode(path.read_bytes(), type=RunRecord)
    except (msgspec.DecodeError, msgspec.ValidationError) as exc:
        raise ActiveObsError(f"{path}: not a run result ({exc})") from None


def load_records(out_dir: Path) -> list[RunRecord]:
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
    progress: Callable[[RunKey, bool], None] | None = None,
) -> list[RunRecord]:
    """Run every scheme `runs` times with seeds scenario.seed, scenario.seed + 1, ..."""
    out_dir.mkdir(parents=True, exist_ok=True)
    scenario_json = scenario.model_dump_json(by_alias=True)
    _write_provenance(scenario, out_dir)
    keys = [RunKey(s, scenario.seed + i) for s in schemes for i in range(runs)]
    todo = [k for k in keys if not (out_dir / "runs" / f"{k.stem}.json").is_file()]
    for key in keys:
        if key not in todo and progress is not None:
            progress(key, True)
    payload = scenario_json.encode()
    if jobs <= 1 or len(todo) <= 1:
        for key in todo:
            _run_one(payload, key.scheme, key.seed, str(out_dir))
            if progress is not None:
                progress(key, False)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {
                key: pool.submit(_run_one, payload, key.scheme, key.seed, str(out_dir))
                for key in todo
            }
            for key, future in futures.items():
                future.result()
                if progress is not None:
                    progress(key, False)
    records = [load_record(out_dir / "runs" / f"{k.stem}.json") for k in keys]
    write_text_atomic(out_dir / "summary.csv", summary_csv(records))
    return records


def _write_provenance(scenario: Scenario, out_dir: Path) -> None:
    write_text_atomic(out_dir / "scenario.yaml", dump_scenario(scenario))
    write_text_atomic(
        out_dir / "version.json", json.dumps({"activeobs": __version__}, indent=2) + "\n"
    )


CSV_FIELDS = (
    "scheme",
    "seed",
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
