"""The layout the paper's story needs (section 5): on the leg from shelf 1 to table 4 the robot
passes within camera reach of shelves 2 and 3 and can verify both with a small detour."""

from __future__ import annotations

import pytest
import shapely
from shapely.geometry import LineString

from activeobs.world.floorplan import FloorPlan
from activeobs.world.paths import Path, PathPlanner
from activeobs.world.viewpoints import coverage_viewpoints
from activeobs.world.visibility import CameraModel

DETOUR_REACH_M = 1.5


@pytest.fixture(scope="module")
def leg(library_plan: FloorPlan, library_planner: PathPlanner) -> Path:
    return library_planner.plan(
        library_plan.place("shelf_1").access_pose.xy(),
        library_plan.place("table_4").access_pose.xy(),
    )


@pytest.mark.parametrize("shelf", ["shelf_2", "shelf_3"])
def test_leg_passes_within_camera_range_of_the_shelf(
    leg: Path, library_plan: FloorPlan, library_camera: CameraModel, shelf: str
) -> None:
    face = LineString(library_plan.place(shelf).face_segment)
    assert leg.as_linestring().distance(face) <= library_camera.range_m


@pytest.mark.parametrize("shelf", ["shelf_2", "shelf_3"])
def test_a_coverage_viewpoint_lies_close_to_the_leg(
    leg: Path,
    library_plan: FloorPlan,
    library_camera: CameraModel,
    library_planner: PathPlanner,
    shelf: str,
) -> None:
    poses = coverage_viewpoints(
        library_plan, library_camera, library_planner, library_plan.place(shelf)
    )
    line = leg.as_linestring()
    nearest_m = min(line.distance(shapely.Point(p.xy())) for p in poses)
    assert nearest_m <= DETOUR_REACH_M


def test_leg_passes_table_2(leg: Path, library_plan: FloorPlan) -> None:
    table = library_plan.place("table_2").polygon
    assert leg.as_linestring().distance(table) <= 1.0
