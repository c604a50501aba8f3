"""Movers: scripted and stochastic moves of objects and people, in the library and a ward."""

from __future__ import annotations

from collections.abc import Callable

from activeobs.robot.skills import (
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

PEOPLE = ("patient_1", "patient_2")
PARCELS = ("parcel_1", "parcel_2")
ROOMS = ("room_1", "room_2")
RACKS = ("rack_1", "rack_2")


def mover_records(sim: WorldSim) -> list[dict[str, object]]:
    return [r for r in sim.event_log() if str(r["event"]).startswith("mover_")]


def test_scripted_moves_take_a_free_slot_and_skips_are_logged(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    events = [
        {"t_s": 5.0, "object": "book_1", "from": "shelf_1", "to": "shelf_3"},
        {"t_s": 6.0, "object": "book_1", "from": "shelf_1", "to": "shelf_4"},  # no longer there
    ]
    sim = WorldSim(make_variant(library_scenario, movers={"events": events}))
    sim.advance(10.0)
    records = mover_records(sim)
    assert [r["event"] for r in records] == ["mover_move", "mover_skip"]
    assert records[0]["slot"] == 1  # book_3 holds the middle slot (2); next in fill order
    assert records[1]["reason"] == "book_1 is at shelf_3, not at shelf_1"
    assert sim.ground_truth.object_places()["book_1"] == "shelf_3"


def test_default_scenario_moves_books_before_the_run(sim: WorldSim) -> None:
    assert sim.now_s == 0.0
    assert sim.ground_truth.object_places() == {
        "book_1": "shelf_1",
        "book_2": "shelf_3",
        "book_3": "shelf_6",
    }


def test_stochastic_movers_use_their_places_and_stop(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    movers = {
        "events": [],
        "stochastic": {"rate_per_s": 0.2, "places": ["shelf_4", "shelf_5"], "until_s": 300.0},
    }
    sim = WorldSim(make_variant(library_scenario, movers=movers))
    sim.advance(1000.0)
    records = mover_records(sim)
    moves = [r for r in records if r["event"] == "mover_move"]
    assert 20 < len(records) < 100  # about 60 expected
    assert all(float(str(r["t_s"])) <= 300.0 for r in records)
    assert all(r["to"] in ("shelf_4", "shelf_5") and r["to"] != r["from"] for r in moves)
    assert sim.next_event_s() is None
    # Objects on one place never share a slot.
    slots: dict[object, tuple[object, object]] = {}
    for r in moves:
        slots[r["object"]] = (r["to"], r["slot"])
    assert len(set(slots.values())) == len(slots)


def test_movers_move_people_and_parcels_alike(make_ward: Callable[..., Scenario]) -> None:
    events = [
        {"t_s": 4.0, "object": "patient_1", "from": "room_1", "to": "room_2"},
        {"t_s": 4.0, "object": "parcel_2", "from": "rack_1", "to": "rack_2"},
        {"t_s": 9.0, "object": "patient_2", "from": "room_2", "to": "room_1"},
    ]
    sim = WorldSim(make_ward(movers={"events": events}))
    sim.advance(5.0)
    assert sim.ground_truth.object_places() == {
        "patient_1": "room_2",  # two slots: room_2 holds both patients now
        "patient_2": "room_2",
        "parcel_1": "rack_1",
        "parcel_2": "rack_2",
    }
    sim.advance(10.0)
    assert sim.ground_truth.object_places()["patient_2"] == "room_1"
    assert [r["object"] for r in mover_records(sim)] == ["patient_1", "parcel_2", "patient_2"]


def test_a_person_takes_a_slot_and_a_full_room_turns_movers_away(
    make_ward: Callable[..., Scenario],
) -> None:
    world = make_ward().world.model_dump()
    world["place_types"]["room"]["slots"] = 1  # one person per room
    events = [{"t_s": 1.0, "object": "patient_1", "from": "room_1", "to": "room_2"}]
    sim = WorldSim(make_ward(world=world, movers={"events": events}))
    sim.advance(2.0)
    [skip] = mover_records(sim)
    assert (skip["event"], skip["reason"]) == ("mover_skip", "room_2 has no free slot")
    assert sim.ground_truth.object_places()["patient_1"] == "room_1"


def test_stochastic_movers_keep_people_in_rooms_and_parcels_on_racks(
    make_ward: Callable[..., Scenario],
) -> None:
    sim = WorldSim(make_ward(movers={"stochastic": {"rate_per_s": 0.5}}))
    sim.advance(400.0)
    moves = [r for r in mover_records(sim) if r["event"] == "mover_move"]
    moved = {r["object"] for r in moves}
    assert moved == set(PEOPLE + PARCELS)  # everyone and everything moved
    for r in moves:
        kind = ROOMS if r["object"] in PEOPLE else RACKS
        assert r["from"] in kind and r["to"] in kind and r["to"] != r["from"]
    places = sim.ground_truth.object_places()
    assert {places[p] for p in PEOPLE} <= set(ROOMS)
    assert {places[p] for p in PARCELS} <= set(RACKS)


def test_stochastic_movers_move_only_what_they_are_told_where_they_are_told(
    make_ward: Callable[..., Scenario],
) -> None:
    stochastic = {"rate_per_s": 0.5, "objects": ["patient_1", "parcel_1"]}
    stochastic["places"] = ["room_2", "rack_2"]  # one room for people, one rack for parcels
    sim = WorldSim(make_ward(movers={"stochastic": stochastic}))
    sim.advance(200.0)
    records = mover_records(sim)
    assert records and {r["object"] for r in records} == {"patient_1", "parcel_1"}
    moves = [r for r in records if r["event"] == "mover_move"]
    assert {(r["object"], r["to"]) for r in moves} == {
        ("patient_1", "room_2"),
        ("parcel_1", "rack_2"),
    }
    # Once there, the only destination allowed is where they are: later events are skips.
    assert len(moves) == 2
    places = sim.ground_truth.object_places()
    assert (places["patient_2"], places["parcel_2"]) == ("room_2", "rack_1")  # never moved


def test_an_object_handed_over_is_out_of_the_movers_reach(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    # A mover wants parcel_1 back on the rack after the robot has handed it to patient_1.
    events = [{"t_s": 500.0, "object": "parcel_1", "from": "room_1", "to": "rack_2"}]
    sim = WorldSim(make_ward(movers={"events": events, "stochastic": {"rate_per_s": 0.01}}))
    for _ in range(10):  # chase patient_1, who may walk off while the robot comes
        if sim.ground_truth.held() == ():
            rack = sim.ground_truth.object_places()["parcel_1"]
            assert rack is not None
            run(sim, NavigateGoal(place=rack))
            run(sim, PickGoal("parcel_1", rack, nominal_s=10.0))
            continue
        room = sim.ground_truth.object_places()["patient_1"]
        assert room is not None
        run(sim, NavigateGoal(place=room))
        give = PlaceGoal(room, "parcel_1", recipient="patient_1", nominal_s=5.0)
        if run(sim, give).state is SkillState.SUCCEEDED:
            break
    handed_s = sim.now_s
    assert handed_s < 500.0
    assert sim.ground_truth.handed_to("parcel_1") == "patient_1"
    sim.advance(1000.0)
    assert sim.ground_truth.object_places()["parcel_1"] is None
    later = [r for r in mover_records(sim) if float(str(r["t_s"])) > handed_s]
    assert all(r.get("object") != "parcel_1" or r["event"] == "mover_skip" for r in later)
    [scripted] = [r for r in later if r["source"] == "scripted"]
    assert scripted["reason"] == "parcel_1 was handed to patient_1"
