from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.robot.skills import (
    NavigateGoal,
    ScanGoal,
    SkillError,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.sim import WorldSim
from activeobs.world.pose import Pose2D

Runner = Callable[[WorldSim, SkillGoal], SkillResult]

SCAN_S = 8.0


def finish(sim: WorldSim, goal_id: str) -> SkillResult:
    while sim.state(goal_id) is SkillState.ACTIVE:
        next_s = sim.next_event_s()
        assert next_s is not None
        sim.advance(next_s)
    [result] = [e for e in sim.poll() if isinstance(e, SkillResult) and e.goal_id == goal_id]
    return result


def test_suspend_detour_and_resume_add_up(
    sim: WorldSim, run: Runner, assert_clearance: Callable[[WorldSim], None]
) -> None:
    goal_id = sim.send_goal(NavigateGoal(place="shelf_6"))
    sim.advance(20.0)
    sim.suspend(goal_id)
    assert sim.state(goal_id) is SkillState.SUSPENDED
    stopped = sim.pose()
    first_leg_m = sim.ground_truth.odometry_m()
    assert first_leg_m > 0.0
    sim.advance(25.0)
    assert sim.pose() == stopped  # a suspended robot stays put
    sim.poll()

    detour = run(sim, NavigateGoal(pose=Pose2D(10.0, 5.0, 0.0)))
    scan = run(sim, ScanGoal("table_3", SCAN_S))
    assert scan.state is SkillState.SUCCEEDED

    sim.resume(goal_id)
    result = finish(sim, goal_id)
    assert result.state is SkillState.SUCCEEDED
    assert result.pose.xy() == sim.floorplan.place("shelf_6").access_pose.xy()
    last_leg_m = result.distance_m - first_leg_m
    assert last_leg_m > 0.0
    assert sim.ground_truth.odometry_m() == pytest.approx(
        first_leg_m + detour.distance_m + last_leg_m
    )
    assert result.elapsed_s == pytest.approx(result.t_s)  # counted from its start at t = 0
    log = [r["event"] for r in sim.event_log() if r.get("goal_id") == goal_id]
    assert log == ["goal_start", "goal_suspend", "goal_resume", "goal_end"]
    assert_clearance(sim)


def test_only_an_active_navigation_can_be_suspended(sim: WorldSim) -> None:
    scan_id = sim.send_goal(ScanGoal(None, SCAN_S))
    with pytest.raises(SkillError, match="only navigation can be suspended"):
        sim.suspend(scan_id)
    sim.advance(10.0)
    nav_id = sim.send_goal(NavigateGoal(place="table_1"))
    sim.advance(12.0)
    sim.suspend(nav_id)
    with pytest.raises(SkillError, match="not active"):
        sim.suspend(nav_id)
    other_id = sim.send_goal(ScanGoal(None, SCAN_S))
    with pytest.raises(SkillError, match="one goal at a time"):
        sim.resume(nav_id)
    with pytest.raises(SkillError, match="not suspended"):
        sim.resume(other_id)


def test_cancel_stops_the_robot_where_it_is(sim: WorldSim) -> None:
    goal_id = sim.send_goal(NavigateGoal(place="table_1"))
    sim.advance(10.0)
    here = sim.pose()
    sim.cancel(goal_id)
    [result] = [e for e in sim.poll() if isinstance(e, SkillResult)]
    assert (result.state, result.t_s, result.pose) == (SkillState.CANCELED, 10.0, here)
    sim.advance(50.0)
    assert sim.pose() == here
    assert sim.ground_truth.odometry_m() == pytest.approx(result.distance_m)


def test_cancel_a_suspended_navigation(sim: WorldSim) -> None:
    goal_id = sim.send_goal(NavigateGoal(place="table_1"))
    sim.advance(4.0)
    sim.suspend(goal_id)
    sim.advance(9.0)
    sim.cancel(goal_id)
    assert sim.state(goal_id) is SkillState.CANCELED
    [result] = [e for e in sim.poll() if isinstance(e, SkillResult)]
    assert result.elapsed_s == 9.0
