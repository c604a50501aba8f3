"""The warehouse and the hospital where the right behavior is known: a world that matches the
robot's knowledge costs active nothing over the oracle, and a moved parcel or patient is
verified, then found, on the way."""

from __future__ import annotations

from typing import Any

import pytest

from activeobs.experiments.run import RunArtifacts, RunContext, run_scenario
from activeobs.scenario import Scenario, load_scenario
from activeobs.scenario.loader import resolve_scenario_path
from tests.integration.conftest import behavior_events


def _small(
    name: str, tasks: list[str], *, moves: list[dict[str, Any]], stale: dict[str, float]
) -> Scenario:
    """The packaged scenario with only `tasks`, no movers but `moves`, and a prior that is the
    truth, fresh, except the facts in `stale` (fact -> age in seconds)."""
    data = load_scenario(resolve_scenario_path(name)).model_dump(by_alias=True)
    data["tasks"] = tasks
    data["movers"] = {"events": moves}
    prior = []
    for obj in data["objects"]:
        fact = f"{LOCATOR[obj['type']]}({obj['name']}, {obj['at']})"
        prior.append({"fact": fact, "confidence": 0.95, "age_s": stale.get(fact, 0.0)})
    data["knowledge"]["prior"] = prior
    return Scenario.model_validate(data)


LOCATOR = {"parcel": "stored", "medicine": "in", "patient": "at"}  # the domains' observables


def _run(scenario: Scenario, scheme: str) -> RunArtifacts:
    return run_scenario(scenario, scheme, context=RunContext.for_scenario(scenario))


def _starts(run: RunArtifacts, name: str) -> list[dict[str, Any]]:
    return [e for e in behavior_events(run.trace) if e["name"] == name and e["event"] == "start"]


def _ends(run: RunArtifacts, name: str) -> list[dict[str, Any]]:
    return [
        e for e in behavior_events(run.trace) if e["name"] == name and e["event"] in ("end", "fail")
    ]


WAREHOUSE_TASKS = ["stored(parcel_11, dock_2)", "stored(parcel_15, dock_3)"]
HOSPITAL_TASKS = ["given(med_1, patient_1)", "given(med_4, patient_4)"]


def _calm_hospital() -> Scenario:
    """Patients who stay put for an hour: their whereabouts decay no faster than medicine's."""
    data = _small("hospital", HOSPITAL_TASKS, moves=[], stale={}).model_dump(by_alias=True)
    data["knowledge"]["half_life_s"]["at"] = 3600.0
    return Scenario.model_validate(data)


@pytest.mark.parametrize(
    "scenario",
    [
        pytest.param(
            lambda: _small("warehouse", WAREHOUSE_TASKS, moves=[], stale={}), id="warehouse"
        ),
        pytest.param(_calm_hospital, id="hospital"),
    ],
)
def test_a_world_as_the_robot_knows_it_costs_active_nothing_over_the_oracle(scenario: Any) -> None:
    world = scenario()
    active, oracle = _run(world, "active"), _run(world, "oracle")
    assert active.metrics.success and oracle.metrics.success
    assert sum(active.metrics.observations.values()) == 0
    assert active.metrics.path_length_m == pytest.approx(oracle.metrics.path_length_m, abs=1e-6)
    assert active.metrics.total_time_s == pytest.approx(oracle.metrics.total_time_s, abs=1e-6)


def test_where_patients_walk_a_belief_that_went_stale_is_verified_where_the_robot_is() -> None:
    # Nothing moves, but at(patient, room) halves every three minutes: by the time the robot
    # comes with patient_4's medicine the belief is below the threshold. Active verifies it at
    # the door, with no detour: the oracle's path, and at most the verifies' time more.
    world = _small("hospital", HOSPITAL_TASKS, moves=[], stale={})
    active, oracle = _run(world, "active"), _run(world, "oracle")
    assert active.metrics.success and oracle.metrics.success
    assert set(active.metrics.observations) == {"verify"}
    assert all("confirmed" in e["reason"] or "seen" in e["reason"] for e in _ends(active, "verify"))
    assert active.metrics.path_length_m == pytest.approx(oracle.metrics.path_length_m, abs=1e-6)
    extra_s = active.metrics.total_time_s - oracle.metrics.total_time_s
    # (less when the scan's turn towards the room replaces the arrival's own turn)
    assert 0.0 < extra_s <= active.metrics.verify_time_s + 1e-6


def test_a_parcel_moved_in_its_aisle_is_verified_then_found_on_the_way() -> None:
    # parcel_15's belief is two hours old (4 half-lives): Algorithm 1 plans a verify. A worker
    # put it one rack along the same aisle; the search looks in that aisle first.
    stale = {"stored(parcel_15, rack_35)": 7200.0}
    moves = [{"t_s": 0.0, "object": "parcel_15", "from": "rack_35", "to": "rack_34"}]
    run = _run(_small("warehouse", WAREHOUSE_TASKS, moves=moves, stale=stale), "active")
    assert run.metrics.success and run.metrics.failed_task_behaviors == 0
    [verify] = _ends(run, "verify")
    assert verify["event"] == "end" and "parcel_15 not at rack_35" in verify["reason"]
    searches = _ends(run, "search")
    assert searches[-1]["reason"] == "parcel_15 seen at rack_34"
    # The verify ran during a drive, suspended for it; all before the pick of parcel_15.
    [verify_start] = _starts(run, "verify")
    suspends = [e for e in behavior_events(run.trace) if e["event"] == "suspend"]
    assert any(e["name"] == "drive" and e["t_s"] == verify_start["t_s"] for e in suspends)
    [pick] = [e for e in _starts(run, "pick") if e["args"][0] == "parcel_15"]
    assert pick["args"] == ["parcel_15", "rack_34"]
    assert searches[-1]["t_s"] < pick["t_s"]


def test_a_patient_who_walked_to_another_room_of_the_ward_is_verified_then_found() -> None:
    # patient_4 was seen in room_6 ten minutes ago (a 3-minute half-life: stale) and walked
    # to room_5, on the same ward: the give goes to room_5 and never fails.
    stale = {"at(patient_4, room_6)": 600.0}
    moves = [{"t_s": 0.0, "object": "patient_4", "from": "room_6", "to": "room_5"}]
    run = _run(_small("hospital", HOSPITAL_TASKS, moves=moves, stale=stale), "active")
    assert run.metrics.success and run.metrics.failed_task_behaviors == 0
    [verify] = [e for e in _ends(run, "verify") if "patient_4" in e["args"][0]]
    assert "patient_4 not at room_6" in verify["reason"]
    [search] = [e for e in _ends(run, "search") if "patient_4" in e["args"][0]]
    assert search["reason"] == "patient_4 seen at room_5"
    # The ward first: the search's first place is a room of patient_4's ward.
    [search_start] = [e for e in _starts(run, "search") if "patient_4" in e["args"][0]]
    assert search_start["args"][1] in {"room_1", "room_2", "room_5", "room_6"}
    [give] = [e for e in _starts(run, "give") if e["args"][1] == "patient_4"]
    assert give["args"] == ["med_4", "patient_4", "room_5"]
    assert search["t_s"] < give["t_s"]
