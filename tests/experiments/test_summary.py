"""summary.csv and the per-scheme summary, on arbitrary run metrics."""

from __future__ import annotations

import csv
import io

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from msgspec.structs import replace

from activeobs.experiments.experiment import (
    CSV_FIELDS,
    RunRecord,
    ratio,
    summarize,
    summary_csv,
    varying_schemes,
)
from activeobs.experiments.metrics import RunMetrics

_amount = st.floats(min_value=0.0, max_value=1e4, allow_nan=False, allow_infinity=False)
_count = st.integers(min_value=0, max_value=20)

metrics = st.builds(
    RunMetrics,
    scheme=st.sampled_from(["active", "reactive", "accompanying", "oracle"]),
    seed=st.integers(min_value=0, max_value=10_000),
    success=st.booleans(),
    deliveries=_count,
    deliveries_planned=_count,
    path_length_m=_amount,
    total_time_s=_amount,
    task_time_s=_amount,
    verify_time_s=_amount,
    search_time_s=_amount,
    failed_task_behaviors=_count,
    observations=st.dictionaries(st.sampled_from(["verify", "search"]), _count),
    replans=_count,
    deadline_overruns=_count,
    messages=_count,
    steps=st.just(()),
    reason=st.just(""),
)
records = st.lists(st.builds(RunRecord, metrics, st.just(()), st.just("0")), max_size=12)


@settings(max_examples=60, deadline=None)
@given(records)
def test_csv_has_one_row_per_run_with_its_values(recs: list[RunRecord]) -> None:
    rows = list(csv.DictReader(io.StringIO(summary_csv(recs))))
    assert len(rows) == len(recs)
    for row, rec in zip(rows, recs, strict=True):
        m = rec.metrics
        assert tuple(row) == CSV_FIELDS
        assert (row["scheme"], int(row["seed"]), row["success"]) == (
            m.scheme,
            m.seed,
            str(int(m.success)),
        )
        assert float(row["path_length_m"]) == pytest.approx(m.path_length_m, abs=5e-4)
        assert float(row["total_time_s"]) == pytest.approx(m.total_time_s, abs=5e-4)
        assert int(row["verify_runs"]) == m.observations.get("verify", 0)
        assert int(row["search_runs"]) == m.observations.get("search", 0)


@settings(max_examples=60, deadline=None)
@given(records)
def test_summary_per_scheme(recs: list[RunRecord]) -> None:
    summaries = summarize(recs)
    by = {s.scheme: s for s in summaries}
    assert sorted(by) == sorted({r.metrics.scheme for r in recs})
    assert sum(s.runs for s in summaries) == len(recs)
    for s in summaries:
        paths = [r.metrics.path_length_m for r in recs if r.metrics.scheme == s.scheme]
        assert 0.0 <= s.success_rate <= 1.0
        assert s.path_sd_m >= 0.0 and s.time_sd_s >= 0.0
        assert min(paths) - 1e-6 <= s.path_mean_m <= max(paths) + 1e-6
        if "oracle" not in by:
            assert s.path_ratio_to_oracle is None
    oracle = by.get("oracle")
    if oracle is not None and oracle.path_mean_m > 0.0:
        assert oracle.path_ratio_to_oracle == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(records)
def test_ratio_is_the_ratio_of_means(recs: list[RunRecord]) -> None:
    summaries = summarize(recs)
    by = {s.scheme: s for s in summaries}
    value = ratio(summaries, "active", "reactive", "path")
    if "active" not in by or "reactive" not in by or by["reactive"].path_mean_m == 0.0:
        assert value is None
    else:
        assert value == pytest.approx(by["active"].path_mean_m / by["reactive"].path_mean_m)


@settings(max_examples=60, deadline=None)
@given(metrics, st.integers(min_value=1, max_value=5))
def test_runs_differing_only_in_seed_count_as_identical(m: RunMetrics, n: int) -> None:
    same = [RunRecord(replace(m, seed=m.seed + i), (), "0") for i in range(n)]
    assert varying_schemes(same) == []
    changed = [*same, RunRecord(replace(m, messages=m.messages + 1), (), "0")]
    assert varying_schemes(changed) == [m.scheme]
