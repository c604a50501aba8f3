from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point

from activeobs.scenario import Scenario
from activeobs.scenario.schema import FurnitureKind, Side
from activeobs.world.floorplan import FloorPlan, slot_fill_order


def test_places_follow_scenario_order(library_scenario: Scenario, library_plan: FloorPlan) -> None:
    assert list(library_plan.places) == [f.name for f in library_scenario.world.furniture]
    assert library_plan.place("shelf_2").name == "shelf_2"
    with pytest.raises(KeyError, match="unknown place 'shelf_9'"):
        library_plan.place("shelf_9")


def test_start_pose_from_scenario(library_scenario: Scenario, library_plan: FloorPlan) -> None:
    start = library_scenario.robot.start
    assert library_plan.start_pose.xy() == (start.x_m, start.y_m)
    assert library_plan.start_pose.yaw_rad == pytest.approx(math.radians(start.yaw_deg))


def test_access_pose_stands_off_the_face_and_faces_the_furniture(
    library_scenario: Scenario, library_plan: FloorPlan
) -> None:
    robot = library_scenario.robot
    for place in library_plan.places.values():
        pose = place.access_pose
        gap_m = place.polygon.exterior.distance(Point(pose.xy())) - robot.radius_m
        assert gap_m == pytest.approx(robot.standoff_m)
        # In front of the face centre, looking back along the normal.
        fx, fy = place.face_center_xy
        nx, ny = place.normal_xy
        assert (pose.x_m - fx) * ny - (pose.y_m - fy) * nx == pytest.approx(0.0, abs=1e-9)
        assert math.cos(pose.yaw_rad) == pytest.approx(-nx, abs=1e-9)
        assert math.sin(pose.yaw_rad) == pytest.approx(-ny, abs=1e-9)


def test_marker_slots_on_shelf_faces_and_table_tops(library_plan: FloorPlan) -> None:
    shelf = library_plan.place("shelf_1")  # west wall, face east at x = 0.4, y in [1.9, 3.1]
    assert shelf.face is Side.EAST
    assert shelf.normal_xy == (1.0, 0.0)
    assert len(shelf.marker_slots) == 5
    assert all(x == pytest.approx(0.4) for x, _ in shelf.marker_slots)
    ys = [y for _, y in shelf.marker_slots]
    (_, y_low), (_, y_high) = shelf.face_segment
    assert ys[0] == pytest.approx(y_low + 0.15)
    assert ys[-1] == pytest.approx(y_high - 0.15)
    gaps = [b - a for a, b in itertools.pairwise(ys)]
    assert gaps == pytest.approx([gaps[0]] * 4)
    assert shelf.look_at_xy == pytest.approx(shelf.face_center_xy)

    table = library_plan.place("table_4")
    assert table.kind is FurnitureKind.TABLE
    assert not table.blocks_view and shelf.blocks_view
    assert len(table.marker_slots) == 3
    centre = table.polygon.centroid
    assert table.look_at_xy == pytest.approx((centre.x, centre.y))
    assert all(table.polygon.contains(Point(xy)) for xy in table.marker_slots)


def test_place_at_finds_the_place_by_its_access_pose(library_plan: FloorPlan) -> None:
    access = library_plan.place("table_2").access_pose
    assert library_plan.place_at((access.x_m + 0.1, access.y_m), tol_m=0.25) == "table_2"
    assert library_plan.place_at((access.x_m + 0.4, access.y_m), tol_m=0.25) is None
    assert library_plan.place_at(library_plan.start_pose.xy(), tol_m=0.25) is None


def test_slot_fill_order_starts_in_the_middle() -> None:
    assert slot_fill_order(5) == (2, 1, 3, 0, 4)
    assert slot_fill_order(3) == (1, 0, 2)
    assert slot_fill_order(1) == (0,)


def test_walls_become_obstacles(small_plan: FloorPlan) -> None:
    names = [o.name for o in small_plan.obstacles]
    assert names == ["shelf_a", "shelf_b", "table_a", "wall_1"]
    wall = small_plan.walls[0]
    assert wall.contains(Point((6.5, 1.0)))
    assert not wall.contains(Point((6.7, 1.0)))


@settings(max_examples=60, deadline=None)
@given(
    face=st.sampled_from(list(Side)),
    size=st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0)),
    kind=st.sampled_from(list(FurnitureKind)),
)
def test_access_pose_is_outside_the_furniture_at_the_standoff(
    face: Side, size: tuple[float, float], kind: FurnitureKind
) -> None:
    scenario = Scenario.model_validate(
        {
            "name": "one",
            "world": {
                "room": {"width_m": 12.0, "height_m": 12.0},
                "furniture": [
                    {
                        "name": "f",
                        "kind": kind,
                        "center": [6.0, 6.0],
                        "size_m": list(size),
                        "face": face,
                    }
                ],
            },
            "robot": {"radius_m": 0.25, "standoff_m": 0.3, "start": {"x_m": 1.0, "y_m": 1.0}},
            "books": [],
            "tasks": [],
        }
    )
    place = FloorPlan.from_scenario(scenario).place("f")
    distance_m = place.polygon.distance(Point(place.access_pose.xy()))
    assert distance_m == pytest.approx(0.25 + 0.3)
    (x1, y1), (x2, y2) = place.face_segment
    # The face lies on the polygon's boundary, on the side the normal points to.
    assert place.polygon.exterior.distance(Point(((x1 + x2) / 2, (y1 + y2) / 2))) < 1e-9
    cx, cy = place.polygon.centroid.x, place.polygon.centroid.y
    assert (x1 - cx) * place.normal_xy[0] + (y1 - cy) * place.normal_xy[1] > 0.0
    expected_slots = 5 if kind is FurnitureKind.SHELF else 3
    assert len(place.marker_slots) == expected_slots
    assert all(place.polygon.buffer(1e-9).covers(Point(xy)) for xy in place.marker_slots)
