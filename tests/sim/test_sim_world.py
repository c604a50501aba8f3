"""The world simulator off the library: a ward where the robot hands parcels to patients, scans
people and parcels alike, and meets injected faults."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.world.motion import MotionModel, NavigationEstimator
from activeobs.world.pose import Pose2D

Runner = Callable[[WorldSim, SkillGoal], SkillResult]

TAKE_S, GIVE_S, LOOK_S = 10.0, 5.0, 6.0


@pytest.fixture
def ward_sim(make_ward: Callable[..., Scenario]) -> WorldSim:
    return WorldSim(make_ward())


def fetch_parcel(sim: WorldSim, run: Runner, parcel: str = "parcel_1") -> None:
    assert run(sim, NavigateGoal(place="rack_1")).state is SkillState.SUCCEEDED
    assert run(sim, PickGoal(parcel, "rack_1", TAKE_S)).state is SkillState.SUCCEEDED


def give(place: str, recipient: str, parcel: str = "parcel_1") -> PlaceGoal:
    return PlaceGoal(place, parcel, recipient=recipient, nominal_s=GIVE_S)


# -- hand-over -----------------------------------------------------------------------------------


def test_a_hand_over_to_a_person_at_the_place_succeeds(ward_sim: WorldSim, run: Runner) -> None:
    fetch_parcel(ward_sim, run)
    run(ward_sim, NavigateGoal(place="room_1"))
    result = run(ward_sim, give("room_1", "patient_1"))
    assert (result.state, result.failure) == (SkillState.SUCCEEDED, None)
    assert result.reason == "handed parcel_1 to patient_1"
    assert result.elapsed_s == pytest.approx(GIVE_S)
    truth = ward_sim.ground_truth
    assert truth.held() == ()
    assert truth.handed_to("parcel_1") == "patient_1"
    assert truth.object_places()["parcel_1"] is None  # on no place: with the patient
    assert truth.object_places()["patient_1"] == "room_1"  # the patient stays where they are
    [handed] = [r for r in ward_sim.event_log() if r["event"] == "object_handed"]
    assert (handed["object"], handed["to"], handed["place"]) == ("parcel_1", "patient_1", "room_1")
    # The parcel is gone from the world: nothing left to hold, place or see.
    again = run(ward_sim, give("room_1", "patient_1"))
    assert (again.state, again.failure) == (SkillState.FAILED, FailureKind.INVALID)
    scan = run(ward_sim, ScanGoal("room_1", LOOK_S)).scan
    assert scan is not None and "room_1" in scan.places_covered
    assert {s.object for s in scan.sightings} == {"patient_1"}


def test_a_hand_over_to_an_absent_person_fails_and_keeps_the_object(
    ward_sim: WorldSim, run: Runner
) -> None:
    fetch_parcel(ward_sim, run)
    run(ward_sim, NavigateGoal(place="room_1"))
    result = run(ward_sim, give("room_1", "patient_2"))  # patient_2 is in room_2
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.ABSENT)
    assert result.reason == "patient_2 is not at room_1"
    assert not FailureKind.ABSENT.transient
    assert result.elapsed_s == pytest.approx(GIVE_S)  # the robot tried for the goal's time
    truth = ward_sim.ground_truth
    assert truth.held() == ("parcel_1",)
    assert truth.handed_to("parcel_1") is None
    assert truth.object_places() == {
        "patient_1": "room_1",
        "patient_2": "room_2",
        "parcel_1": None,
        "parcel_2": "rack_1",
    }
    assert not [r for r in ward_sim.event_log() if r["event"] == "object_handed"]
    # Still holding it, the robot can hand it to the right person.
    assert run(ward_sim, give("room_1", "patient_1")).state is SkillState.SUCCEEDED


def test_a_person_walking_off_as_the_hand_over_ends_makes_it_fail(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    probe = WorldSim(make_ward())
    fetch_parcel(probe, run)
    end_s = run(probe, NavigateGoal(place="room_1")).t_s + GIVE_S
    events = [{"t_s": end_s, "object": "patient_1", "from": "room_1", "to": "room_2"}]
    sim = WorldSim(make_ward(movers={"events": events}))
    fetch_parcel(sim, run)
    run(sim, NavigateGoal(place="room_1"))
    result = run(sim, give("room_1", "patient_1"))
    # At equal times the mover goes first.
    assert (result.state, result.failure, result.t_s) == (
        SkillState.FAILED,
        FailureKind.ABSENT,
        end_s,
    )
    assert sim.ground_truth.held() == ("parcel_1",)


def test_a_hand_over_needs_the_robot_at_the_place(ward_sim: WorldSim, run: Runner) -> None:
    fetch_parcel(ward_sim, run)
    result = run(ward_sim, give("room_1", "patient_1"))  # still at rack_1
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.NOT_AT_PLACE)
    assert result.elapsed_s == 0.0
    assert ward_sim.ground_truth.held() == ("parcel_1",)


# -- seeing, driving ---------------------------------------------------------------------------


def test_a_scan_sees_people_and_parcels_by_their_markers(ward_sim: WorldSim, run: Runner) -> None:
    run(ward_sim, NavigateGoal(place="room_2"))
    room = run(ward_sim, ScanGoal("room_2", LOOK_S)).scan
    assert room is not None
    assert [(s.marker_id, s.object, s.place) for s in room.sightings] == [
        (12, "patient_2", "room_2")
    ]
    run(ward_sim, NavigateGoal(place="rack_1"))
    rack = run(ward_sim, ScanGoal("rack_1", LOOK_S)).scan
    assert rack is not None and "rack_1" in rack.places_covered
    assert sorted((s.marker_id, s.object) for s in rack.sightings if s.place == "rack_1") == [
        (21, "parcel_1"),
        (22, "parcel_2"),
    ]


def test_navigation_in_the_ward_takes_the_estimated_time(ward_sim: WorldSim, run: Runner) -> None:
    estimator = NavigationEstimator(
        ward_sim.floorplan, ward_sim.planner, MotionModel.from_scenario(ward_sim.scenario.robot)
    )
    pose = ward_sim.pose()
    for place in ("rack_2", "room_1", "rack_1", "room_2"):
        expected_s = estimator.to_place_s(pose, place)
        result = run(ward_sim, NavigateGoal(place=place))
        assert result.state is SkillState.SUCCEEDED
        assert result.elapsed_s == pytest.approx(expected_s)
        assert result.pose.xy() == pytest.approx(ward_sim.floorplan.place(place).access_pose.xy())
        pose = result.pose


def test_an_unreachable_pose_fails_as_unreachable(ward_sim: WorldSim, run: Runner) -> None:
    result = run(ward_sim, NavigateGoal(pose=Pose2D(10.0, 7.6)))  # inside rack_1
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.UNREACHABLE)
    assert "inside rack_1" in result.reason


# -- injected faults ---------------------------------------------------------------------------


def test_an_aborted_navigation_stops_on_the_way(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    healthy = WorldSim(make_ward())
    full = run(healthy, NavigateGoal(place="rack_1"))
    sim = WorldSim(make_ward(faults={"navigation_abort": 1.0}))
    result = run(sim, NavigateGoal(place="rack_1"))
    assert (result.state, result.failure, result.reason) == (
        SkillState.FAILED,
        FailureKind.FAULT,
        "navigation aborted",
    )
    assert FailureKind.FAULT.transient
    # Somewhere between 10 % and 90 % of the way, and the robot stays there.
    assert 0.1 * full.t_s <= result.t_s <= 0.9 * full.t_s
    assert 0.0 < result.distance_m < full.distance_m
    assert math.dist(result.pose.xy(), full.pose.xy()) > 0.1
    sim.advance(sim.now_s + 50.0)
    assert sim.pose() == result.pose
    assert sim.ground_truth.odometry_m() == pytest.approx(result.distance_m)


def test_a_navigation_with_nowhere_to_go_never_aborts(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(make_ward(faults={"navigation_abort": 1.0}))
    here = sim.pose()
    result = run(sim, NavigateGoal(pose=here))  # already there, already facing that way
    assert (result.state, result.t_s, result.pose) == (SkillState.SUCCEEDED, 0.0, here)
    # A turn on the spot does move: it may be aborted.
    turn = run(sim, NavigateGoal(pose=Pose2D(here.x_m, here.y_m, here.yaw_rad + 2.0)))
    assert (turn.state, turn.failure) == (SkillState.FAILED, FailureKind.FAULT)
    assert 0.0 < turn.elapsed_s < 2.0 / sim.scenario.robot.angular_speed_radps


def test_a_failed_grasp_leaves_the_object_where_it_is(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    moved = [{"t_s": 0.0, "object": "parcel_2", "from": "rack_1", "to": "rack_2"}]
    sim = WorldSim(make_ward(faults={"grasp_failure": 1.0}, movers={"events": moved}))
    run(sim, NavigateGoal(place="rack_1"))
    result = run(sim, PickGoal("parcel_1", "rack_1", TAKE_S))
    assert (result.state, result.failure, result.reason) == (
        SkillState.FAILED,
        FailureKind.FAULT,
        "grasp failed",
    )
    assert result.elapsed_s == pytest.approx(TAKE_S)
    assert sim.ground_truth.held() == ()
    assert sim.ground_truth.object_places()["parcel_1"] == "rack_1"
    # An absent object fails as absent, whatever the grasp would have done.
    absent = run(sim, PickGoal("parcel_2", "rack_1", TAKE_S))
    assert (absent.failure, absent.reason) == (FailureKind.ABSENT, "parcel_2 is not at rack_1")
    assert absent.elapsed_s == pytest.approx(sim.scenario.simulation.absent_attempt_s)


@pytest.mark.parametrize("recipient", [None, "patient_1"], ids=["place", "hand-over"])
def test_a_failed_place_or_hand_over_keeps_the_object(
    make_ward: Callable[..., Scenario], run: Runner, recipient: str | None
) -> None:
    sim = WorldSim(make_ward(faults={"place_failure": 1.0}))
    fetch_parcel(sim, run)
    run(sim, NavigateGoal(place="room_1"))
    result = run(sim, PlaceGoal("room_1", "parcel_1", recipient=recipient, nominal_s=GIVE_S))
    assert (result.state, result.failure) == (SkillState.FAILED, FailureKind.FAULT)
    assert result.reason == ("place failed" if recipient is None else "hand-over failed")
    assert sim.ground_truth.held() == ("parcel_1",)
    assert sim.ground_truth.handed_to("parcel_1") is None
