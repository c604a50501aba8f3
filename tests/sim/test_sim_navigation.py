from __future__ import annotations

import math
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.robot.skills import NavigateGoal, SkillFeedback, SkillGoal, SkillResult, SkillState
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.world.motion import MotionModel, NavigationEstimator
from activeobs.world.pose import Pose2D, wrap_angle

Runner = Callable[[WorldSim, SkillGoal], SkillResult]


@pytest.fixture(scope="module")
def shared_sim(library_scenario: Scenario) -> WorldSim:
    return WorldSim(library_scenario)


def estimator(sim: WorldSim) -> NavigationEstimator:
    return NavigationEstimator(
        sim.floorplan, sim.planner, MotionModel.from_scenario(sim.scenario.robot)
    )


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(0.0, 16.0),
    y=st.floats(0.0, 10.0),
    yaw=st.floats(-math.pi, math.pi),
)
def test_navigation_never_enters_furniture_or_walls(
    shared_sim: WorldSim,
    run: Runner,
    assert_clearance: Callable[[WorldSim], None],
    x: float,
    y: float,
    yaw: float,
) -> None:
    shared_sim.reset()
    start = shared_sim.pose()
    expected_s = None
    if shared_sim.planner.is_free((x, y)):
        expected_s = estimator(shared_sim).estimate_s(start, Pose2D(x, y, yaw))
    result = run(shared_sim, NavigateGoal(pose=Pose2D(x, y, yaw)))
    if expected_s is None:
        assert result.state is SkillState.FAILED
        assert result.reason.startswith(f"goal ({x:.2f}, {y:.2f}) is ")
        assert result.t_s == 0.0 and result.distance_m == 0.0
        assert shared_sim.pose() == start
        return
    assert result.state is SkillState.SUCCEEDED
    assert result.t_s == pytest.approx(expected_s)
    assert result.pose.xy() == (x, y)
    assert wrap_angle(result.pose.yaw_rad - yaw) == pytest.approx(0.0, abs=1e-9)
    assert result.distance_m == pytest.approx(shared_sim.ground_truth.odometry_m())
    assert_clearance(shared_sim)


def test_navigate_to_a_place_ends_at_its_access_pose(sim: WorldSim, run: Runner) -> None:
    access = sim.floorplan.place("table_4").access_pose
    path = sim.planner.plan(sim.pose().xy(), access.xy())
    expected_s = estimator(sim).to_place_s(sim.pose(), "table_4")
    result = run(sim, NavigateGoal(place="table_4"))
    assert result.state is SkillState.SUCCEEDED
    assert result.pose.xy() == access.xy()
    assert result.pose.yaw_rad == pytest.approx(access.yaw_rad)
    assert result.distance_m == pytest.approx(path.length_m)
    assert result.elapsed_s == pytest.approx(expected_s)
    corners = [(x, y) for _, x, y in sim.ground_truth.trajectory()]
    assert corners == [pytest.approx(w) for w in path.waypoints]


def test_unreachable_goal_fails_at_once_with_the_reason(
    sim: WorldSim, make_variant: Callable[..., Scenario]
) -> None:
    goal_id = sim.send_goal(NavigateGoal(pose=Pose2D(2.8, 4.8)))
    assert sim.state(goal_id) is SkillState.FAILED
    [result] = sim.poll()
    assert isinstance(result, SkillResult)
    assert result.reason == "goal (2.80, 4.80) is inside table_2 (inflated by the robot radius)"
    assert result.t_s == 0.0
    # The next goal can start straight away.
    assert sim.state(sim.send_goal(NavigateGoal(place="table_1"))) is SkillState.ACTIVE


def test_goal_in_a_walled_off_corner_fails_without_hanging(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    walls = [
        {"start": [12.0, 0.0], "end": [12.0, 1.6], "thickness_m": 0.1},
        {"start": [12.0, 1.6], "end": [16.0, 1.6], "thickness_m": 0.1},
    ]
    boxed = make_variant(library_scenario, world={"walls": walls})
    sim = WorldSim(boxed)
    result = run(sim, NavigateGoal(pose=Pose2D(14.0, 0.8)))
    assert result.state is SkillState.FAILED
    start = boxed.robot.start
    assert result.reason == (
        f"no collision-free path from ({start.x_m:.2f}, {start.y_m:.2f}) to (14.00, 0.80)"
    )


def test_feedback_reports_progress_at_the_requested_time(sim: WorldSim) -> None:
    goal_id = sim.send_goal(NavigateGoal(place="shelf_4"))
    distances = []
    for t_s in (1.0, 2.5, 7.0, 12.0):
        events = sim.advance(t_s)
        [feedback] = events
        assert isinstance(feedback, SkillFeedback)
        assert feedback.goal_id == goal_id
        assert feedback.t_s == t_s and feedback.elapsed_s == t_s
        assert feedback.pose == sim.pose()
        distances.append(feedback.distance_m)
    assert distances == sorted(distances)
    assert distances[-1] > 0.0
    assert distances[-1] == pytest.approx(sim.ground_truth.odometry_m())
