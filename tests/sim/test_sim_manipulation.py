from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    FetchGoal,
    NavigateGoal,
    PlaceGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim

Runner = Callable[[LibrarySim, SkillGoal], SkillResult]


def test_fetch_of_a_moved_book_fails_and_still_costs_time(sim: LibrarySim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_2"))
    result = run(sim, FetchGoal("book_2", "shelf_2"))  # readers moved it to shelf_3 at t = 0
    assert result.state is SkillState.FAILED
    assert result.reason == "book_2 is not on shelf_2"
    assert result.elapsed_s == sim.scenario.durations.fetch_failed_s
    assert sim.ground_truth.holding() is None


def test_fetch_then_place_delivers_the_book(sim: LibrarySim, run: Runner) -> None:
    durations = sim.scenario.durations
    run(sim, NavigateGoal(place="shelf_1"))
    fetched = run(sim, FetchGoal("book_1", "shelf_1"))
    assert fetched.state is SkillState.SUCCEEDED
    assert fetched.elapsed_s == pytest.approx(durations.fetch_s)
    assert sim.ground_truth.holding() == "book_1"
    assert sim.ground_truth.book_places()["book_1"] is None
    run(sim, NavigateGoal(place="table_4"))
    placed = run(sim, PlaceGoal("table_4"))
    assert placed.state is SkillState.SUCCEEDED
    assert placed.elapsed_s == pytest.approx(durations.place_s)
    assert sim.ground_truth.holding() is None
    assert sim.ground_truth.book_places()["book_1"] == "table_4"


def test_fetch_and_place_need_the_robot_at_the_place(sim: LibrarySim, run: Runner) -> None:
    result = run(sim, FetchGoal("book_1", "shelf_1"))
    assert result.state is SkillState.FAILED
    assert result.reason.startswith("not at place shelf_1: ")
    assert result.elapsed_s == 0.0
    run(sim, NavigateGoal(place="table_4"))
    empty_handed = run(sim, PlaceGoal("table_4"))
    assert (empty_handed.state, empty_handed.reason) == (SkillState.FAILED, "not holding a book")


def test_a_second_fetch_while_holding_fails(sim: LibrarySim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, FetchGoal("book_1", "shelf_1"))
    run(sim, NavigateGoal(place="shelf_3"))
    again = run(sim, FetchGoal("book_2", "shelf_3"))
    assert (again.state, again.reason) == (SkillState.FAILED, "already holding book_1")
    assert sim.ground_truth.book_places()["book_2"] == "shelf_3"


def test_a_held_book_is_never_moved_by_scripted_readers(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    events = [{"t_s": 60.0, "book": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = LibrarySim(make_variant(library_scenario, readers={"events": events}))
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, FetchGoal("book_1", "shelf_1"))
    assert sim.now_s < 60.0
    sim.advance(100.0)
    assert sim.ground_truth.holding() == "book_1"
    [skip] = [r for r in sim.event_log() if r["event"] == "reader_skip"]
    assert skip["reason"] == "book_1 is held by the robot" and skip["t_s"] == 60.0


def test_a_held_book_is_never_moved_by_stochastic_readers(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    readers = {"events": [], "stochastic": {"rate_per_s": 0.05}}
    sim = LibrarySim(make_variant(library_scenario, readers=readers))
    for _ in range(30):  # chase book_1 until a fetch succeeds before readers move it again
        place = sim.ground_truth.book_places()["book_1"]
        assert place is not None
        run(sim, NavigateGoal(place=place))
        if run(sim, FetchGoal("book_1", place)).state is SkillState.SUCCEEDED:
            break
    assert sim.ground_truth.holding() == "book_1"
    start_s = sim.now_s
    sim.advance(start_s + 4000.0)
    assert sim.ground_truth.holding() == "book_1"
    moves = [r for r in sim.event_log() if r["event"] == "reader_move" and r["t_s"] > start_s]
    assert len(moves) > 100  # readers were busy meanwhile
    assert all(r["book"] != "book_1" for r in moves)


def test_duration_jitter_is_seeded_and_bounded(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = LibrarySim(make_variant(library_scenario, durations={"jitter_fraction": 0.2}))
    elapsed = []
    for seed in range(5):
        sim.reset(seed)
        run(sim, NavigateGoal(place="shelf_2"))
        elapsed.append(run(sim, FetchGoal("book_2", "shelf_2")).elapsed_s)
    nominal_s = library_scenario.durations.fetch_failed_s
    assert all(0.8 * nominal_s <= e <= 1.2 * nominal_s for e in elapsed)
    assert len(set(elapsed)) == 5
    sim.reset(3)
    run(sim, NavigateGoal(place="shelf_2"))
    assert run(sim, FetchGoal("book_2", "shelf_2")).elapsed_s == elapsed[3]
