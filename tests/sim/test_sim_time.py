from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    FetchGoal,
    NavigateGoal,
    ScanGoal,
    SkillError,
    SkillFeedback,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim
from activeobs.world.pose import Pose2D

Runner = Callable[[LibrarySim, SkillGoal], SkillResult]


def test_a_skill_ending_inside_the_interval_ends_at_its_exact_time(sim: LibrarySim) -> None:
    goal_id = sim.send_goal(ScanGoal(None))
    assert sim.next_event_s() == 8.0
    events = sim.advance(20.0)
    [result] = events
    assert isinstance(result, SkillResult)
    assert (result.goal_id, result.t_s, result.elapsed_s) == (goal_id, 8.0, 8.0)
    assert sim.now_s == 20.0
    assert sim.next_event_s() is None  # no goal, no readers
    assert sim.advance(30.0) == []  # nothing active: no feedback


def test_advance_and_poll_see_the_same_events(sim: LibrarySim) -> None:
    sim.send_goal(NavigateGoal(place="table_1"))
    returned = sim.advance(3.0) + sim.advance(200.0)
    assert [type(e) for e in returned] == [SkillFeedback, SkillResult]
    assert sim.poll() == returned
    assert sim.poll() == []


def test_advance_also_returns_results_emitted_by_send_goal_and_cancel(sim: LibrarySim) -> None:
    failed = sim.send_goal(FetchGoal("book_1", "shelf_1"))  # not at shelf_1
    canceled = sim.send_goal(NavigateGoal(place="table_1"))
    sim.advance(2.0)
    sim.cancel(canceled)
    events = sim.advance(2.0)
    assert [(e.goal_id, e.state) for e in events if isinstance(e, SkillResult)] == [
        (canceled, SkillState.CANCELED)
    ]
    assert sim.state(failed) is SkillState.FAILED


def test_step_is_advance_by_a_duration(sim: LibrarySim) -> None:
    sim.send_goal(ScanGoal(None))
    sim.step(3.0)
    sim.step(3.0)
    assert sim.now_s == 6.0
    [result] = sim.step(3.0)
    assert isinstance(result, SkillResult) and result.t_s == 8.0


def test_time_cannot_go_back(sim: LibrarySim) -> None:
    sim.advance(5.0)
    with pytest.raises(ValueError, match="cannot go back"):
        sim.advance(4.0)
    assert sim.advance(5.0) == []


def test_reader_events_happen_at_their_exact_time(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    events = [{"t_s": 12.5, "book": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = LibrarySim(make_variant(library_scenario, readers={"events": events}))
    assert sim.next_event_s() == 12.5
    sim.advance(12.0)
    assert sim.ground_truth.book_places()["book_1"] == "shelf_1"
    sim.advance(40.0)
    assert sim.ground_truth.book_places()["book_1"] == "shelf_4"
    [move] = [r for r in sim.event_log() if r["event"] == "reader_move"]
    assert move["t_s"] == 12.5 and move["to"] == "shelf_4"


def test_a_reader_taking_the_book_as_the_fetch_ends_wins(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = LibrarySim(library_scenario)
    arrive_s = run(sim, NavigateGoal(place="shelf_1")).t_s
    fetch_end_s = arrive_s + library_scenario.durations.fetch_s
    events = [{"t_s": fetch_end_s, "book": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = LibrarySim(make_variant(library_scenario, readers={"events": events}))
    run(sim, NavigateGoal(place="shelf_1"))
    result = run(sim, FetchGoal("book_1", "shelf_1"))
    assert result.state is SkillState.FAILED
    assert result.reason == "book_1 was taken from shelf_1 during the fetch"
    assert result.t_s == fetch_end_s


def test_requests_the_backend_cannot_accept(sim: LibrarySim) -> None:
    sim.send_goal(ScanGoal(None))
    with pytest.raises(SkillError, match="one goal at a time"):
        sim.send_goal(ScanGoal(None))
    sim.advance(10.0)
    with pytest.raises(SkillError, match="unknown goal id"):
        sim.state("g99")
    with pytest.raises(SkillError, match="exactly one of place and pose"):
        sim.send_goal(NavigateGoal(place="table_1", pose=Pose2D(1.0, 1.0)))
    with pytest.raises(SkillError, match="unknown place 'desk'"):
        sim.send_goal(NavigateGoal(place="desk"))
    with pytest.raises(SkillError, match="unknown book 'book_9'"):
        sim.send_goal(FetchGoal("book_9", "shelf_1"))
    with pytest.raises(SkillError, match="already ended"):
        sim.cancel("g1")
