"""Off the demo: the layouts and knowledge that used to stall or fail a run (issue 9).

Each case changes the packaged library scenario in one way that broke it, runs the schemes, and
checks that the run ends all delivered or with an explained failure, never a stall or a crash.
"""

from __future__ import annotations

from typing import Any

import pytest

from activeobs.experiments.run import RunArtifacts, RunContext, run_scenario
from activeobs.runtime.outcome import Outcome
from activeobs.scenario.checks import check_scenario
from activeobs.scenario.schema import MoverEvent, Place, Scenario, WorldObject
from tests.integration.conftest import behavior_events, trace_records

SCHEMES = ("active", "reactive", "accompanying", "oracle")


def changed(model: Any, **fields: Any) -> Any:
    return model.model_copy(update=fields)


def valid(scenario: Scenario) -> Scenario:
    assert check_scenario(scenario) == []
    return scenario


def runs(scenario: Scenario, schemes: tuple[str, ...] = SCHEMES, **kw: Any) -> dict[str, Any]:
    context = RunContext.for_scenario(scenario)
    return {s: run_scenario(scenario, s, context=context, **kw) for s in schemes}


def assert_all_delivered(artifacts: RunArtifacts) -> None:
    m = artifacts.metrics
    assert m.outcome == "succeeded", f"{m.scheme}: {m.outcome}: {m.reason}"
    assert m.deliveries == m.deliveries_planned


def test_with_no_prior_knowledge_every_scheme_searches_and_delivers(
    library_scenario: Scenario,
) -> None:
    scenario = valid(
        changed(library_scenario, knowledge=changed(library_scenario.knowledge, prior=()))
    )
    for scheme, artifacts in runs(scenario).items():
        assert_all_delivered(artifacts)
        if scheme != "oracle":
            assert artifacts.metrics.observations.get("search", 0) >= 1
            assert artifacts.metrics.path_length_m > 0.0


@pytest.mark.parametrize("seed", [7, 8, 9, 10, 11])
def test_a_book_lost_again_after_it_was_found_is_searched_for_again(
    library_scenario: Scenario, seed: int
) -> None:
    # A 20 % miss rate: a found book is later "not seen" where it is, and becomes unknown.
    scenario = valid(
        changed(library_scenario, camera=changed(library_scenario.camera, miss_probability=0.2))
    )
    artifacts = run_scenario(scenario, "accompanying", seed=seed)
    assert artifacts.metrics.outcome in ("succeeded", "failed"), artifacts.metrics.reason
    if artifacts.metrics.outcome == "failed":
        assert "given up" in artifacts.metrics.reason


def _wide_shelves(scenario: Scenario) -> Scenario:
    def widened(f: Place) -> Place:
        if f.type != "shelf":
            return f
        x, y = f.size_m
        return changed(f, size_m=(x, 2.0) if y > x else (2.0, y))

    world = changed(scenario.world, places=tuple(widened(f) for f in scenario.world.places))
    return valid(changed(scenario, world=world))


def test_a_fetch_after_an_observation_moved_the_robot_drives_back_first(
    library_scenario: Scenario,
) -> None:
    # 2 m shelves: a scan from the fetch pose does not cover them, so a verify right before the
    # fetch looks from elsewhere and leaves the robot away from where the fetch must start.
    results = runs(_wide_shelves(library_scenario))
    for artifacts in results.values():
        assert_all_delivered(artifacts)
    events = behavior_events(results["accompanying"].trace)
    # It drives back as a behavior of its own, before the fetch starts: the fetch keeps to its
    # limit and never fails for being in the wrong place.
    approaches = [e for e in events if e["name"] == "approach" and e["event"] == "end"]
    assert approaches and all(e["args"][0].startswith("shelf_") for e in approaches)
    assert not any(e["event"] in ("fail", "retry") and e["name"] == "fetch" for e in events)
    assert results["accompanying"].metrics.deadline_overruns == 0


def test_active_without_detours_still_delivers(library_scenario: Scenario) -> None:
    scheduling = changed(library_scenario.scheduling, max_detour_s=0.0)
    scenario = valid(changed(library_scenario, scheduling=scheduling))
    assert_all_delivered(run_scenario(scenario, "active"))


def test_books_on_tables_are_fetched_by_every_scheme(library_scenario: Scenario) -> None:
    books = tuple(
        changed(b, at="table_1") if b.name == "book_3" else b for b in library_scenario.objects
    )
    movers = changed(library_scenario.movers, events=library_scenario.movers.events[:1])
    scenario = valid(changed(library_scenario, objects=books, movers=movers))
    for artifacts in runs(scenario).values():
        assert_all_delivered(artifacts)
        fetched = [
            e["args"]
            for e in behavior_events(artifacts.trace)
            if e["name"] == "fetch" and e["event"] == "end"
        ]
        assert ["book_3", "table_1"] in fetched


def _one_slot_table_4(scenario: Scenario, *extra: WorldObject, filler: str) -> Scenario:
    """table_4 (book_1's destination) has one slot, and a reader fills it at t = 5."""
    places = tuple(changed(f, slots=1) if f.name == "table_4" else f for f in scenario.world.places)
    books = (*scenario.objects, *extra)
    source = next(b.at for b in books if b.name == filler)
    if filler == "book_3":
        source = "shelf_3"
    events = (
        scenario.movers.events[0],
        MoverEvent(t_s=5.0, object=filler, from_place=source, to_place="table_4"),
    )
    return valid(
        changed(
            scenario,
            world=changed(scenario.world, places=places),
            objects=books,
            movers=changed(scenario.movers, events=events),
        )
    )


def test_a_destination_filled_for_a_while_is_delivered_to_later(library_scenario: Scenario) -> None:
    # book_3 fills table_4; the robot parks book_1 elsewhere, and delivers it once it has taken
    # book_3 away to its own destination.
    scenario = _one_slot_table_4(library_scenario, filler="book_3")
    for scheme, artifacts in runs(scenario, ("active", "reactive", "accompanying")).items():
        assert_all_delivered(artifacts)
        placed = [
            tuple(e["args"])
            for e in behavior_events(artifacts.trace)
            if e["name"] == "place" and e["event"] == "end"
        ]
        assert placed[0][0] == "book_1" and placed[0][1] != "table_4", scheme  # parked
        assert ("book_1", "table_4") in placed


def test_a_destination_full_for_good_is_an_explained_give_up(library_scenario: Scenario) -> None:
    # A book no task moves fills table_4 for the rest of the run.
    spare = WorldObject(name="book_9", type="book", marker_id=9, at="shelf_4")
    scenario = _one_slot_table_4(library_scenario, spare, filler="book_9")
    for scheme, artifacts in runs(scenario, ("active", "reactive", "accompanying")).items():
        m = artifacts.metrics
        assert m.outcome == "failed", f"{scheme}: {m.reason}"
        assert "book_1: table_4 is full" in m.reason
        failed_places = [
            e
            for e in behavior_events(artifacts.trace)
            if e["name"] == "place" and e["event"] == "fail"
        ]
        assert 1 <= len(failed_places) <= 3  # tried again a bounded number of times
        records = trace_records(artifacts.trace)
        finished = [r["msg"] for r in records if r["topic"] == "run/finished"]
        assert [g["task"] for g in finished[0]["given_up"]] == ["book_1"]
        # The robot does not carry the book to the end: it puts it down elsewhere.
        placed = [
            e["args"]
            for e in behavior_events(artifacts.trace)
            if e["name"] == "place" and e["event"] == "end"
        ]
        assert any(args[0] == "book_1" and args[1] != "table_4" for args in placed)


def test_skill_faults_are_retried_or_given_up_with_a_reason(library_scenario: Scenario) -> None:
    faults = changed(
        library_scenario.faults, navigation_abort=0.3, grasp_failure=0.3, place_failure=0.3
    )
    scenario = valid(changed(library_scenario, faults=faults))
    retried = 0
    for artifacts in runs(scenario).values():
        m = artifacts.metrics
        assert m.outcome in ("succeeded", "failed"), m.reason
        if m.outcome == "failed":
            assert "given up" in m.reason and "failed behaviors" in m.reason
        retried += sum(1 for e in behavior_events(artifacts.trace) if e["event"] == "retry")
    assert retried > 0


def test_readers_leave_delivered_books_alone_unless_told_otherwise(
    library_scenario: Scenario,
) -> None:
    # book_1 reaches table_4 at about 100 s; a reader tries to take it at 200 s.
    take = MoverEvent(t_s=200.0, object="book_1", from_place="table_4", to_place="shelf_5")
    movers = changed(library_scenario.movers, events=(*library_scenario.movers.events, take))
    spared = valid(changed(library_scenario, movers=movers))
    artifacts = run_scenario(spared, "active")
    assert_all_delivered(artifacts)
    assert artifacts.metrics.undone == ()
    assert "book_1 was delivered; movers leave it alone" in artifacts.sim_log

    taken = valid(changed(library_scenario, movers=changed(movers, spare_delivered=False)))
    artifacts = run_scenario(taken, "active")
    m = artifacts.metrics
    assert m.outcome == "succeeded" and m.deliveries == 3  # the robot did deliver it
    assert m.undone == ("book_1",)
    assert m.reason.endswith("at the end book_1 had been moved off its destination")


def test_every_outcome_has_its_exit_code() -> None:
    codes = {o: o.exit_code for o in Outcome}
    assert codes[Outcome.SUCCEEDED] == 0
    assert len(set(codes.values())) == len(codes)
    assert 2 not in codes.values()  # left to usage errors
