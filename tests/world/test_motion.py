from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.scenario import Scenario
from activeobs.world.floorplan import FloorPlan
from activeobs.world.motion import MotionModel, NavigationEstimator
from activeobs.world.paths import NoPathError, Path, PathPlanner
from activeobs.world.pose import Pose2D, wrap_angle

MOTION = MotionModel(linear_speed_mps=0.5, angular_speed_radps=1.0)


def test_straight_drive_after_turning_towards_it() -> None:
    path = Path.through([(0.0, 0.0), (2.0, 0.0)])
    start = Pose2D(0.0, 0.0, math.pi / 2)
    # Turn 90 degrees (1.571 s), drive 2 m (4 s), then turn to face north again (1.571 s).
    assert MOTION.travel_time_s(start, path, None) == pytest.approx(math.pi / 2 + 4.0)
    assert MOTION.travel_time_s(start, path, math.pi / 2) == pytest.approx(math.pi + 4.0)


def test_turns_at_each_waypoint_the_short_way() -> None:
    path = Path.through([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    primitives = MOTION.primitives(Pose2D(0.0, 0.0, 0.0), path, math.pi)
    kinds = ["turn" if p.is_turn else "drive" for p in primitives]
    assert kinds == ["drive", "turn", "drive", "turn", "drive"]  # already facing east; ends west
    assert sum(p.distance_m for p in primitives) == pytest.approx(3.0)
    assert MOTION.travel_time_s(Pose2D(0.0, 0.0, 0.0), path, math.pi) == pytest.approx(
        3.0 / 0.5 + 2 * math.pi / 2
    )
    # From yaw 170 deg to -170 deg is a 20 deg turn, not 340.
    turn = MOTION.turn(Pose2D(0.0, 0.0, math.radians(170)), math.radians(-170))
    assert turn is not None
    assert turn.duration_s == pytest.approx(math.radians(20))
    assert turn.pose_at(turn.duration_s / 2).yaw_rad == pytest.approx(-math.pi, abs=1e-9)


def test_pure_turn_has_no_distance() -> None:
    path = Path.through([(1.0, 1.0), (1.0, 1.0)])
    primitives = MOTION.primitives(Pose2D(1.0, 1.0, 0.0), path, 1.0)
    assert len(primitives) == 1
    assert primitives[0].is_turn and primitives[0].distance_m == 0.0
    assert MOTION.travel_time_s(Pose2D(1.0, 1.0, 0.0), path, 0.0) == 0.0


@settings(max_examples=100, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=6),
    yaw=st.floats(-math.pi, math.pi),
    final=st.one_of(st.none(), st.floats(-math.pi, math.pi)),
)
def test_primitives_chain_and_add_up(
    points: list[tuple[float, float]], yaw: float, final: float | None
) -> None:
    path = Path.through(points)
    start = Pose2D(points[0][0], points[0][1], yaw)
    primitives = MOTION.primitives(start, path, final)
    pose = start
    for p in primitives:
        assert p.start == pose
        assert p.pose_at(0.0).xy() == pytest.approx(p.start.xy())
        assert p.pose_at(p.duration_s).xy() == pytest.approx(p.end.xy())
        pose = p.end
    assert pose.xy() == pytest.approx(path.waypoints[-1])
    if final is not None:
        assert wrap_angle(pose.yaw_rad - final) == pytest.approx(0.0, abs=1e-9)
    total_s = MOTION.travel_time_s(start, path, final)
    assert total_s == pytest.approx(sum(p.duration_s for p in primitives))
    assert total_s >= path.length_m / MOTION.linear_speed_mps - 1e-9
    assert sum(p.distance_m for p in primitives) == pytest.approx(path.length_m)


def test_estimator_costs_a_detour(
    library_scenario: Scenario, library_plan: FloorPlan, library_planner: PathPlanner
) -> None:
    estimator = NavigationEstimator(
        library_plan, library_planner, MotionModel.from_scenario(library_scenario.robot)
    )
    here = library_plan.start_pose
    direct_s = estimator.to_place_s(here, "table_4")
    via = library_plan.place("table_2").access_pose
    detour_s = estimator.estimate_s(here, via) + estimator.to_place_s(via, "table_4")
    assert detour_s > direct_s > 0.0
    path = estimator.path(here, library_plan.place("table_4").access_pose)
    assert direct_s >= path.length_m / library_scenario.robot.linear_speed_mps
    assert estimator.between_places_s("shelf_1", "shelf_1") == 0.0
    with pytest.raises(NoPathError):
        estimator.estimate_s(here, Pose2D(2.8, 4.8))


def test_travel_table_equals_one_estimate_per_pair(
    library_scenario: Scenario, library_plan: FloorPlan, library_planner: PathPlanner
) -> None:
    estimator = NavigationEstimator(
        library_plan, library_planner, MotionModel.from_scenario(library_scenario.robot)
    )
    poses = [p.access_pose for p in library_plan.places.values()]
    starts = [library_plan.start_pose, *poses]
    goals = [*poses, Pose2D(2.8, 4.8)]  # the last one is inside table_2
    table = estimator.travel_matrix_s(starts, goals)
    assert table.shape == (len(starts), len(goals))
    for i, start in enumerate(starts):
        for j, goal in enumerate(goals):
            try:
                expected = estimator.estimate_s(start, goal)
            except NoPathError:
                expected = math.inf
            assert table[i, j] == expected
    assert math.isinf(table[0, -1]) and math.isfinite(table[0, 0])


_COORD = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    points=st.lists(st.tuples(_COORD, _COORD), min_size=1, max_size=6),
    yaw=st.floats(min_value=-4.0, max_value=4.0),
    final=st.one_of(st.none(), st.floats(min_value=-4.0, max_value=4.0)),
)
def test_travel_time_is_exactly_the_summed_primitives(
    points: list[tuple[float, float]], yaw: float, final: float | None
) -> None:
    # Agents cost detours with travel_time_s and the simulator drives the primitives: the
    # same float, or an estimate would differ from the drive it predicts.
    path = Path.through(points)
    start = Pose2D(points[0][0], points[0][1], yaw)
    expected = sum(p.duration_s for p in MOTION.primitives(start, path, final))
    assert MOTION.travel_time_s(start, path, final) == expected
