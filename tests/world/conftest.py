"""Fixtures for the static world model: the library map and a small synthetic room."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from activeobs.scenario import Scenario
from activeobs.world.floorplan import FloorPlan
from activeobs.world.paths import PathPlanner
from activeobs.world.visibility import CameraModel

# Shelves hold objects along their face and block the camera; tables hold them on their top.
PLACE_TYPES: dict[str, Any] = {
    "shelf": {"slots": 5, "occludes": True, "surface": "face"},
    "table": {"slots": 3, "occludes": False, "surface": "top"},
}


def small_room(**overrides: Any) -> Scenario:
    """A 10 m x 8 m room: shelf_a on the west wall facing east, shelf_b free-standing in the
    middle facing east (it hides shelf_a from the east), table_a in the south-east behind a
    partition wall at x = 6.5 (y 0 to 2.5)."""
    data: dict[str, Any] = {
        "name": "small",
        "world": {
            "room": {"width_m": 10.0, "height_m": 8.0},
            "walls": [{"start": [6.5, 0.0], "end": [6.5, 2.5], "thickness_m": 0.2}],
            "place_types": PLACE_TYPES,
            "places": [
                {
                    "name": "shelf_a",
                    "type": "shelf",
                    "center": [0.2, 4.0],
                    "size_m": [0.4, 1.2],
                    "face": "east",
                },
                {
                    "name": "shelf_b",
                    "type": "shelf",
                    "center": [4.0, 4.0],
                    "size_m": [0.4, 2.0],
                    "face": "east",
                },
                {
                    "name": "table_a",
                    "type": "table",
                    "center": [8.0, 1.5],
                    "size_m": [1.2, 0.8],
                    "face": "north",
                },
            ],
        },
        "robot": {"radius_m": 0.3, "standoff_m": 0.5, "start": {"x_m": 2.0, "y_m": 1.0}},
        "camera": {"fov_deg": 60.0, "range_m": 3.0, "max_view_angle_deg": 60.0},
        "objects": [{"name": "book_1", "type": "book", "marker_id": 1, "at": "shelf_a"}],
        "tasks": [],
    }
    data.update(overrides)
    return Scenario.model_validate(data)


@pytest.fixture(scope="session")
def make_small_room() -> Callable[..., Scenario]:
    """`small_room` as a fixture, for tests that vary a section of it."""
    return small_room


@pytest.fixture(scope="session")
def small_scenario() -> Scenario:
    return small_room()


@pytest.fixture(scope="session")
def small_plan(small_scenario: Scenario) -> FloorPlan:
    return FloorPlan.from_scenario(small_scenario)


@pytest.fixture(scope="session")
def library_plan(library_scenario: Scenario) -> FloorPlan:
    return FloorPlan.from_scenario(library_scenario)


@pytest.fixture(scope="session")
def library_planner(library_scenario: Scenario, library_plan: FloorPlan) -> PathPlanner:
    return PathPlanner(library_plan, library_scenario.robot.radius_m)


@pytest.fixture(scope="session")
def library_camera(library_scenario: Scenario) -> CameraModel:
    return CameraModel.from_scenario(library_scenario.camera)
