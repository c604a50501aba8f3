"""The paper's story on the default library scenario (section 5.2.1, Fig. 13)."""

from __future__ import annotations

from typing import Any

import pytest

from activeobs.experiments.run import RunArtifacts, RunContext, run_scenario
from activeobs.scenario.schema import Scenario
from tests.integration.conftest import behavior_events


@pytest.fixture(scope="module")
def active_run(library_scenario: Scenario, library_context: RunContext) -> RunArtifacts:
    return run_scenario(library_scenario, "active", context=library_context)


def _interval(events: list[dict[str, Any]], name: str, args_start: tuple[str, ...]) -> tuple:
    starts = [
        e
        for e in events
        if e["name"] == name
        and tuple(e["args"][: len(args_start)]) == args_start
        and e["event"] == "start"
    ]
    assert starts, f"no {name}{args_start} started"
    bid = starts[0]["behavior_id"]
    end = next(e for e in events if e["behavior_id"] == bid and e["event"] in ("end", "fail"))
    return starts[0]["t_s"], end["t_s"], end


def test_active_delivers_everything_without_failures_or_overruns(active_run: RunArtifacts) -> None:
    m = active_run.metrics
    assert m.success and m.deliveries == 3
    assert m.failed_task_behaviors == 0
    assert m.deadline_overruns == 0


def test_verify_of_book_2_runs_and_fails_on_the_way_to_table_4(active_run: RunArtifacts) -> None:
    events = behavior_events(active_run.trace)
    leg_start, leg_end, _ = _interval(events, "goto_table", ("shelf_1", "table_4"))
    v_start, v_end, v_result = _interval(events, "verify", ("on(book_2, shelf_2)",))
    assert leg_start < v_start < v_end < leg_end
    assert "book_2 not at shelf_2" in v_result["reason"]
    # The navigation was suspended for it, and resumed after it.
    suspends = [e for e in events if e["name"] == "goto_table" and e["event"] == "suspend"]
    assert any(abs(e["t_s"] - v_start) < 1e-6 for e in suspends)


def test_search_finds_book_2_on_shelf_3_before_table_4(active_run: RunArtifacts) -> None:
    events = behavior_events(active_run.trace)
    _, leg_end, _ = _interval(events, "goto_table", ("shelf_1", "table_4"))
    _, s_end, s_result = _interval(events, "search", ("on(book_2, ?)",))
    assert s_end < leg_end
    assert s_result["reason"] == "book_2 seen at shelf_3"


def test_fetch_of_book_2_goes_straight_to_shelf_3(active_run: RunArtifacts) -> None:
    events = behavior_events(active_run.trace)
    fetches = [e for e in events if e["name"] == "fetch" and e["event"] == "start"]
    assert [tuple(e["args"]) for e in fetches] == [
        ("book_1", "shelf_1"),
        ("book_2", "shelf_3"),
        ("book_3", "shelf_6"),
    ]
    gotos = [
        tuple(e["args"]) for e in events if e["name"] == "goto_shelf" and e["event"] == "start"
    ]
    assert ("table_4", "shelf_3") in gotos
    assert all(args[-1] != "shelf_2" for args in gotos)


def test_observations_never_overrun_their_own_limit(active_run: RunArtifacts) -> None:
    events = behavior_events(active_run.trace)
    verifies = [e for e in events if e["name"] == "verify"]
    starts = {e["behavior_id"]: e["t_s"] for e in verifies if e["event"] == "start"}
    for e in verifies:
        if e["event"] == "end":
            assert e["t_s"] - starts[e["behavior_id"]] <= e["max_duration_s"] + 1e-6
