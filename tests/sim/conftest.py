"""Fixtures for the simulator tests: the library and a small ward of people and parcels,
scenario variants, and a helper to run a goal to its end."""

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
from activeobs.sim import WorldSim

Runner = Callable[[WorldSim, SkillGoal], SkillResult]


def variant(scenario: Scenario, **sections: Any) -> Scenario:
    """`scenario` with some sections' fields replaced (a dict section is updated, anything
    else replaced), validated again."""
    data = scenario.model_dump(by_alias=True)
    for section, fields in sections.items():
        if isinstance(data.get(section), dict) and isinstance(fields, dict):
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
    return variant(library_scenario, simulation={"jitter_fraction": 0.0})


# -- a ward: people in rooms, parcels on racks ---------------------------------------------------


def _place(
    name: str, type_: str, center: tuple[float, float], size: tuple[float, float], face: str
) -> dict[str, Any]:
    return {"name": name, "type": type_, "center": center, "size_m": size, "face": face}


def ward(**overrides: Any) -> Scenario:
    """A 12 m x 8 m ward, no jitter. Two rooms on the north side (two slots each, objects on
    their top), where patient_1 and patient_2 stand; two racks holding parcels on their face:
    rack_1 in the north-east (parcel_1 and parcel_2), rack_2 in the south-east (empty).

    The simulator needs no domain: which objects are people is the scenario's business."""
    data: dict[str, Any] = {
        "name": "ward",
        "seed": 3,
        "world": {
            "room": {"width_m": 12.0, "height_m": 8.0},
            "place_types": {
                "room": {"slots": 2, "occludes": False, "surface": "top"},
                "rack": {"slots": 3, "occludes": True, "surface": "face"},
            },
            "places": [
                _place("room_1", "room", (2.0, 6.5), (1.6, 1.0), "south"),
                _place("room_2", "room", (6.0, 6.5), (1.6, 1.0), "south"),
                _place("rack_1", "rack", (10.0, 7.6), (1.2, 0.4), "south"),
                _place("rack_2", "rack", (10.0, 0.4), (1.2, 0.4), "north"),
            ],
        },
        "robot": {"radius_m": 0.3, "standoff_m": 0.5, "start": {"x_m": 6.0, "y_m": 3.0}},
        "simulation": {"jitter_fraction": 0.0, "absent_attempt_s": 15.0},
        "objects": [
            {"name": "patient_1", "type": "patient", "marker_id": 11, "at": "room_1"},
            {"name": "patient_2", "type": "patient", "marker_id": 12, "at": "room_2"},
            {"name": "parcel_1", "type": "parcel", "marker_id": 21, "at": "rack_1"},
            {"name": "parcel_2", "type": "parcel", "marker_id": 22, "at": "rack_1"},
        ],
        "tasks": ["delivered(parcel_1, patient_1)"],
    }
    for section, fields in overrides.items():
        if isinstance(data.get(section), dict) and isinstance(fields, dict):
            data[section] = data[section] | fields
        else:
            data[section] = fields
    return Scenario.model_validate(data)


@pytest.fixture(scope="session")
def make_ward() -> Callable[..., Scenario]:
    return ward


# -- running goals ---------------------------------------------------------------------------


def run_goal(sim: WorldSim, goal: SkillGoal) -> SkillResult:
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
def sim(library_scenario: Scenario) -> WorldSim:
    return WorldSim(library_scenario)


def _dense_points(trajectory: list[tuple[float, float, float]], step_m: float) -> np.ndarray:
    points = [np.array(trajectory[0][1:])]
    for (_, ax, ay), (_, bx, by) in itertools.pairwise(trajectory):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step_m))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        points.append(np.array([ax, ay]) + t * np.array([bx - ax, by - ay]))
    return np.vstack(points)


def check_clearance(sim: WorldSim, step_m: float = 0.01) -> None:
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
def assert_clearance() -> Callable[[WorldSim], None]:
    return check_clearance
