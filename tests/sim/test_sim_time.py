"""Virtual time: events at their exact times, what advance returns, and refused requests."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    SkillError,
    SkillFeedback,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.world.pose import Pose2D

Runner = Callable[[WorldSim, SkillGoal], SkillResult]

SCAN_S, FETCH_S = 8.0, 25.0  # the library's durations_s, as its agents pass them


def test_a_skill_ending_inside_the_interval_ends_at_its_exact_time(sim: WorldSim) -> None:
    goal_id = sim.send_goal(ScanGoal(None, SCAN_S))
    assert sim.next_event_s() == SCAN_S
    events = sim.advance(20.0)
    [result] = events
    assert isinstance(result, SkillResult)
    assert (result.goal_id, result.t_s, result.elapsed_s) == (goal_id, SCAN_S, SCAN_S)
    assert sim.now_s == 20.0
    assert sim.next_event_s() is None  # no goal, no movers
    assert sim.advance(30.0) == []  # nothing active: no feedback


def test_advance_and_poll_see_the_same_events(sim: WorldSim) -> None:
    sim.send_goal(NavigateGoal(place="table_1"))
    returned = sim.advance(3.0) + sim.advance(200.0)
    assert [type(e) for e in returned] == [SkillFeedback, SkillResult]
    assert sim.poll() == returned
    assert sim.poll() == []


def test_advance_also_returns_results_emitted_by_send_goal_and_cancel(sim: WorldSim) -> None:
    failed = sim.send_goal(PickGoal("book_1", "shelf_1", FETCH_S))  # not at shelf_1
    canceled = sim.send_goal(NavigateGoal(place="table_1"))
    sim.advance(2.0)
    sim.cancel(canceled)
    events = sim.advance(2.0)
    assert [(e.goal_id, e.state) for e in events if isinstance(e, SkillResult)] == [
        (canceled, SkillState.CANCELED)
    ]
    assert sim.state(failed) is SkillState.FAILED


def test_step_is_advance_by_a_duration(sim: WorldSim) -> None:
    sim.send_goal(ScanGoal(None, SCAN_S))
    sim.step(3.0)
    sim.step(3.0)
    assert sim.now_s == 6.0
    [result] = sim.step(3.0)
    assert isinstance(result, SkillResult) and result.t_s == SCAN_S


def test_time_cannot_go_back(sim: WorldSim) -> None:
    sim.advance(5.0)
    with pytest.raises(ValueError, match="cannot go back"):
        sim.advance(4.0)
    assert sim.advance(5.0) == []


def test_mover_events_happen_at_their_exact_time(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    events = [{"t_s": 12.5, "object": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = WorldSim(make_variant(library_scenario, movers={"events": events}))
    assert sim.next_event_s() == 12.5
    sim.advance(12.0)
    assert sim.ground_truth.object_places()["book_1"] == "shelf_1"
    sim.advance(40.0)
    assert sim.ground_truth.object_places()["book_1"] == "shelf_4"
    [move] = [r for r in sim.event_log() if r["event"] == "mover_move"]
    assert move["t_s"] == 12.5 and move["to"] == "shelf_4"


def test_a_mover_taking_the_book_as_the_pick_ends_wins(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(library_scenario)
    arrive_s = run(sim, NavigateGoal(place="shelf_1")).t_s
    pick_end_s = arrive_s + FETCH_S
    events = [{"t_s": pick_end_s, "object": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = WorldSim(make_variant(library_scenario, movers={"events": events}))
    run(sim, NavigateGoal(place="shelf_1"))
    result = run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.ABSENT)
    assert result.reason == "book_1 was taken from shelf_1 during the pick"
    assert result.t_s == pick_end_s
    assert sim.ground_truth.object_places()["book_1"] == "shelf_4"


def test_requests_the_backend_cannot_accept(sim: WorldSim) -> None:
    sim.send_goal(ScanGoal(None, SCAN_S))
    with pytest.raises(SkillError, match="one goal at a time"):
        sim.send_goal(ScanGoal(None, SCAN_S))
    sim.advance(10.0)
    with pytest.raises(SkillError, match="unknown goal id"):
        sim.state("g99")
    with pytest.raises(SkillError, match="exactly one of place and pose"):
        sim.send_goal(NavigateGoal(place="table_1", pose=Pose2D(1.0, 1.0)))
    with pytest.raises(SkillError, match="exactly one of place and pose"):
        sim.send_goal(NavigateGoal())
    with pytest.raises(SkillError, match="unknown place 'desk'"):
        sim.send_goal(NavigateGoal(place="desk"))
    with pytest.raises(SkillError, match="unknown place 'desk'"):
        sim.send_goal(ScanGoal("desk", SCAN_S))
    with pytest.raises(SkillError, match="unknown object 'book_9'"):
        sim.send_goal(PickGoal("book_9", "shelf_1", FETCH_S))
    with pytest.raises(SkillError, match="unknown object or person 'reader_1'"):
        sim.send_goal(PlaceGoal("table_1", "book_1", recipient="reader_1"))
    with pytest.raises(SkillError, match="already ended"):
        sim.cancel("g1")
    # A refused goal leaves no trace: the next one gets the next id.
    assert sim.send_goal(ScanGoal(None, SCAN_S)) == "g2"
