"""Pick and place in the library: durations from the goals, absent objects, and movers."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim

Runner = Callable[[WorldSim, SkillGoal], SkillResult]

FETCH_S, PLACE_S = 25.0, 12.0  # the library's durations_s, as its agents pass them


def test_these_are_the_nominal_times_the_library_gives(library_scenario: Scenario) -> None:
    durations = library_scenario.durations_s
    assert (durations["fetch"], durations["place"]) == (FETCH_S, PLACE_S)
    assert durations["search"] == durations["verify"] == 8.0  # SCAN_S of the other tests


def test_pick_of_a_moved_book_fails_and_still_costs_time(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_2"))
    result = run(sim, PickGoal("book_2", "shelf_2", FETCH_S))  # moved to shelf_3 at t = 0
    assert result.state is SkillState.FAILED
    assert result.failure is FailureKind.ABSENT
    assert result.reason == "book_2 is not at shelf_2"
    # Not the goal's nominal time: trying for an absent object takes the scenario's attempt time.
    assert result.elapsed_s == sim.scenario.simulation.absent_attempt_s != FETCH_S
    assert sim.ground_truth.held() == ()


def test_pick_then_place_delivers_the_book(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_1"))
    picked = run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    assert picked.state is SkillState.SUCCEEDED and picked.failure is None
    assert picked.elapsed_s == pytest.approx(FETCH_S)
    assert sim.ground_truth.held() == ("book_1",)
    assert sim.ground_truth.object_places()["book_1"] is None
    run(sim, NavigateGoal(place="table_4"))
    placed = run(sim, PlaceGoal("table_4", "book_1", nominal_s=PLACE_S))
    assert placed.state is SkillState.SUCCEEDED
    assert placed.elapsed_s == pytest.approx(PLACE_S)
    assert sim.ground_truth.held() == ()
    assert sim.ground_truth.object_places()["book_1"] == "table_4"
    assert sim.ground_truth.handed_to("book_1") is None
    [placed_record] = [r for r in sim.event_log() if r["event"] == "object_placed"]
    assert (placed_record["object"], placed_record["place"]) == ("book_1", "table_4")


def test_a_place_without_an_object_puts_down_what_is_held(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    run(sim, NavigateGoal(place="table_1"))
    assert run(sim, PlaceGoal("table_1", nominal_s=PLACE_S)).state is SkillState.SUCCEEDED
    assert sim.ground_truth.object_places()["book_1"] == "table_1"


def test_pick_and_place_need_the_robot_at_the_place(sim: WorldSim, run: Runner) -> None:
    result = run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.NOT_AT_PLACE)
    assert result.reason.startswith("not at place shelf_1: ")
    assert result.elapsed_s == 0.0
    run(sim, NavigateGoal(place="table_4"))
    empty_handed = run(sim, PlaceGoal("table_4", nominal_s=PLACE_S))
    assert (empty_handed.state, empty_handed.failure) == (SkillState.FAILED, FailureKind.INVALID)
    assert empty_handed.reason == "not carrying exactly one object"
    assert empty_handed.elapsed_s == 0.0


def test_placing_another_object_than_the_held_one_is_invalid(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    wrong = run(sim, PlaceGoal("shelf_1", "book_2", nominal_s=PLACE_S))
    assert (wrong.state, wrong.failure, wrong.reason) == (
        SkillState.FAILED,
        FailureKind.INVALID,
        "not carrying book_2",
    )
    assert sim.ground_truth.held() == ("book_1",)


def test_a_second_pick_while_holding_fails(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    run(sim, NavigateGoal(place="shelf_3"))
    again = run(sim, PickGoal("book_2", "shelf_3", FETCH_S))
    assert (again.state, again.failure, again.reason) == (
        SkillState.FAILED,
        FailureKind.INVALID,
        "already carrying book_1",
    )
    assert sim.ground_truth.object_places()["book_2"] == "shelf_3"


def test_a_cart_carries_up_to_its_capacity_and_puts_down_the_named_object(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    robot = library_scenario.robot.model_dump() | {"carry_capacity": 2}
    sim = WorldSim(make_variant(library_scenario, robot=robot))
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    run(sim, NavigateGoal(place="shelf_3"))
    second = run(sim, PickGoal("book_2", "shelf_3", FETCH_S))
    assert second.state is SkillState.SUCCEEDED
    assert sim.ground_truth.held() == ("book_1", "book_2")
    run(sim, NavigateGoal(place="shelf_1"))
    third = run(sim, PickGoal("book_3", "shelf_1", FETCH_S))
    assert (third.failure, third.reason) == (FailureKind.INVALID, "already carrying book_1, book_2")
    # Two objects carried: a place must name which one goes down.
    run(sim, NavigateGoal(place="table_4"))
    unnamed = run(sim, PlaceGoal("table_4", None, nominal_s=PLACE_S))
    assert (unnamed.failure, unnamed.reason) == (
        FailureKind.INVALID,
        "not carrying exactly one object",
    )
    placed = run(sim, PlaceGoal("table_4", "book_2", nominal_s=PLACE_S))
    assert placed.state is SkillState.SUCCEEDED
    assert sim.ground_truth.held() == ("book_1",)
    assert sim.ground_truth.object_places()["book_2"] == "table_4"


def test_placing_on_a_full_place_fails_and_keeps_the_object(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    # Table 1 is full (three slots): book_1 cannot go there.
    objects = [o.model_dump() for o in library_scenario.objects] + [
        {"name": f"book_{i}", "type": "book", "marker_id": i, "at": "table_1"} for i in (4, 5, 6)
    ]
    sim = WorldSim(make_variant(library_scenario, objects=objects))
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    run(sim, NavigateGoal(place="table_1"))
    full = run(sim, PlaceGoal("table_1", "book_1", nominal_s=PLACE_S))
    assert (full.state, full.failure) == (SkillState.FAILED, FailureKind.FULL)
    assert full.reason == "table_1 has no free slot"
    assert sim.ground_truth.held() == ("book_1",)


def test_a_held_book_is_never_moved_by_scripted_movers(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    events = [{"t_s": 60.0, "object": "book_1", "from": "shelf_1", "to": "shelf_4"}]
    sim = WorldSim(make_variant(library_scenario, movers={"events": events}))
    run(sim, NavigateGoal(place="shelf_1"))
    run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
    assert sim.now_s < 60.0
    sim.advance(100.0)
    assert sim.ground_truth.held() == ("book_1",)
    [skip] = [r for r in sim.event_log() if r["event"] == "mover_skip"]
    assert skip["reason"] == "book_1 is held by the robot" and skip["t_s"] == 60.0


def test_a_held_book_is_never_moved_by_stochastic_movers(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    movers = {"events": [], "stochastic": {"rate_per_s": 0.05}}
    sim = WorldSim(make_variant(library_scenario, movers=movers))
    for _ in range(30):  # chase book_1 until a pick succeeds before movers move it again
        place = sim.ground_truth.object_places()["book_1"]
        assert place is not None
        run(sim, NavigateGoal(place=place))
        if run(sim, PickGoal("book_1", place, FETCH_S)).state is SkillState.SUCCEEDED:
            break
    assert sim.ground_truth.held() == ("book_1",)
    start_s = sim.now_s
    sim.advance(start_s + 4000.0)
    assert sim.ground_truth.held() == ("book_1",)
    moves = [r for r in sim.event_log() if r["event"] == "mover_move" and r["t_s"] > start_s]
    assert len(moves) > 100  # movers were busy meanwhile
    assert all(r["object"] != "book_1" for r in moves)


def test_a_delivered_book_is_spared_unless_the_scenario_says_otherwise(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    def deliver_then_wait(spare: bool) -> list[str]:
        arrive_s = 200.0  # a scripted mover tries to take book_1 off table_4 after the delivery
        events = [{"t_s": arrive_s, "object": "book_1", "from": "table_4", "to": "shelf_4"}]
        movers = {"events": events, "spare_delivered": spare}
        sim = WorldSim(make_variant(library_scenario, movers=movers))
        run(sim, NavigateGoal(place="shelf_1"))
        run(sim, PickGoal("book_1", "shelf_1", FETCH_S))
        run(sim, NavigateGoal(place="table_4"))
        run(sim, PlaceGoal("table_4", "book_1", nominal_s=PLACE_S))
        assert sim.now_s < arrive_s
        sim.advance(arrive_s)
        place = sim.ground_truth.object_places()["book_1"]
        return [str(place)] + [r["event"] for r in sim.event_log() if r["t_s"] == arrive_s]

    assert deliver_then_wait(spare=True) == ["table_4", "mover_skip"]
    assert deliver_then_wait(spare=False) == ["shelf_4", "mover_move"]
