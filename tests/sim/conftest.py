"""Fixtures for the simulator tests: scenario variants and a helper to run a goal to its end."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import shapely

from activeobs.robot.skills import SkillGoal, SkillResult
from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim

Runner = Callable[[LibrarySim, SkillGoal], SkillResult]


def variant(scenario: Scenario, **sections: dict[str, Any]) -> Scenario:
    """`scenario` with some sections' fields replaced, validated again."""
    data = scenario.model_dump(by_alias=True)
    for section, fields in sections.items():
        if isinstance(data.get(section), dict):
            data[section].update(fields)
        else:
            data[section] = fields
    return Scenario.model_validate(data)


@pytest.fixture(scope="session")
def make_variant() -> Callable[..., Scenario]:
    return variant


@pytest.fixture(scope="session")
def library_scenario(library_scenario: Scenario) -> Scenario:
    """The default library without its duration jitter: these tests check exact durations.
    (Jitter has tests of its own, which switch it on explicitly.)"""
    return variant(library_scenario, durations={"jitter_fraction": 0.0})


def run_goal(sim: LibrarySim, goal: SkillGoal) -> SkillResult:
    """Send `goal` and step exactly to each next event until its result arrives."""
    goal_id = sim.send_goal(goal)
    for _ in range(10_000):
        results = [e for e in sim.poll() if isinstance(e, SkillResult) and e.goal_id == goal_id]
        if results:
            return results[0]
        next_s = sim.next_event_s()
        assert next_s is not None, "an active goal always has a next event"
        sim.advance(next_s)
    raise AssertionError(f"{goal} did not end")


@pytest.fixture(scope="session")
def run() -> Runner:
    return run_goal


@pytest.fixture
def sim(library_scenario: Scenario) -> LibrarySim:
    return LibrarySim(library_scenario)


def _dense_points(trajectory: list[tuple[float, float, float]], step_m: float) -> np.ndarray:
    points = [np.array(trajectory[0][1:])]
    for (_, ax, ay), (_, bx, by) in itertools.pairwise(trajectory):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step_m))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        points.append(np.array([ax, ay]) + t * np.array([bx - ax, by - ay]))
    return np.vstack(points)


def check_clearance(sim: LibrarySim, step_m: float = 0.01) -> None:
    """The executed trajectory, sampled every `step_m`, keeps the robot radius from every
    obstacle and from the room's walls."""
    radius_m = sim.scenario.robot.radius_m
    points = _dense_points(sim.ground_truth.trajectory(), step_m)
    geoms = shapely.points(points)
    for obstacle in sim.floorplan.obstacles:
        clearance_m = shapely.distance(obstacle.polygon, geoms)
        assert clearance_m.min() >= radius_m - 1e-6, obstacle.name
    room = sim.scenario.world.room
    assert points[:, 0].min() >= radius_m - 1e-6
    assert points[:, 1].min() >= radius_m - 1e-6
    assert points[:, 0].max() <= room.width_m - radius_m + 1e-6
    assert points[:, 1].max() <= room.height_m - radius_m + 1e-6


@pytest.fixture(scope="session")
def assert_clearance() -> Callable[[LibrarySim], None]:
    return check_clearance
