from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

from activeobs.scenario import Scenario
from activeobs.scenario.schema import Side, Surface
from activeobs.world.floorplan import FloorPlan, slot_fill_order


def test_places_follow_scenario_order(library_scenario: Scenario, library_plan: FloorPlan) -> None:
    assert list(library_plan.places) == [p.name for p in library_scenario.world.places]
    assert library_plan.place("shelf_2").name == "shelf_2"
    with pytest.raises(KeyError, match="unknown place 'shelf_9'"):
        library_plan.place("shelf_9")


def test_start_pose_from_scenario(library_scenario: Scenario, library_plan: FloorPlan) -> None:
    start = library_scenario.robot.start
    assert library_plan.start_pose.xy() == (start.x_m, start.y_m)
    assert library_plan.start_pose.yaw_rad == pytest.approx(math.radians(start.yaw_deg))


def test_access_pose_stands_off_the_face_and_faces_the_place(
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
    assert (shelf.type, shelf.surface) == ("shelf", Surface.FACE)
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
    assert (table.type, table.surface) == ("table", Surface.TOP)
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


def test_a_place_overrides_its_types_defaults(make_small_room: Callable[..., Scenario]) -> None:
    base = make_small_room()
    places = [p.model_dump() for p in base.world.places]
    places[0] |= {"slots": 2, "occludes": False, "surface": "top"}  # shelf_a: a shelf, but...
    places[2] |= {"occludes": True}  # table_a
    world = base.world.model_dump() | {"places": places}
    plan = FloorPlan.from_scenario(make_small_room(world=world))
    shelf_a, shelf_b, table_a = (plan.place(n) for n in ("shelf_a", "shelf_b", "table_a"))
    assert (len(shelf_a.marker_slots), shelf_a.blocks_view, shelf_a.surface) == (
        2,
        False,
        Surface.TOP,
    )
    # A top surface puts the slots on the centre line, inside the polygon, not on the face.
    assert all(x == pytest.approx(0.2) for x, _ in shelf_a.marker_slots)
    assert (len(shelf_b.marker_slots), shelf_b.blocks_view, shelf_b.surface) == (
        5,
        True,
        Surface.FACE,
    )
    assert table_a.blocks_view and len(table_a.marker_slots) == 3
    assert [o.name for o in plan.obstacles if o.blocks_view] == [
        "shelf_b",
        "table_a",
        "wall_1",
    ]


def test_a_type_without_defaults_gets_the_schemas(make_small_room: Callable[..., Scenario]) -> None:
    world = make_small_room().world.model_dump() | {"place_types": {}}
    plan = FloorPlan.from_scenario(make_small_room(world=world))
    for place in plan.places.values():
        assert (len(place.marker_slots), place.blocks_view, place.surface) == (
            3,
            False,
            Surface.TOP,
        )


@settings(max_examples=60, deadline=None)
@given(
    face=st.sampled_from(list(Side)),
    size=st.tuples(st.floats(0.3, 3.0), st.floats(0.3, 3.0)),
    surface=st.sampled_from(list(Surface)),
    slots=st.integers(1, 8),
)
def test_access_pose_is_outside_the_place_at_the_standoff(
    face: Side, size: tuple[float, float], surface: Surface, slots: int
) -> None:
    scenario = Scenario.model_validate(
        {
            "name": "one",
            "world": {
                "room": {"width_m": 12.0, "height_m": 12.0},
                "place_types": {"rack": {"slots": slots, "surface": surface}},
                "places": [
                    {
                        "name": "f",
                        "type": "rack",
                        "center": [6.0, 6.0],
                        "size_m": list(size),
                        "face": face,
                    }
                ],
            },
            "robot": {"radius_m": 0.25, "standoff_m": 0.3, "start": {"x_m": 1.0, "y_m": 1.0}},
            "objects": [],
            "tasks": [],
        }
    )
    place = FloorPlan.from_scenario(scenario).place("f")
    assert (place.type, place.surface, place.blocks_view) == ("rack", surface, False)
    distance_m = place.polygon.distance(Point(place.access_pose.xy()))
    assert distance_m == pytest.approx(0.25 + 0.3)
    (x1, y1), (x2, y2) = place.face_segment
    # The face lies on the polygon's boundary, on the side the normal points to.
    assert place.polygon.exterior.distance(Point(((x1 + x2) / 2, (y1 + y2) / 2))) < 1e-9
    cx, cy = place.polygon.centroid.x, place.polygon.centroid.y
    assert (x1 - cx) * place.normal_xy[0] + (y1 - cy) * place.normal_xy[1] > 0.0
    assert len(place.marker_slots) == slots
    assert all(place.polygon.buffer(1e-9).covers(Point(xy)) for xy in place.marker_slots)
    on_face = [
        LineString(place.face_segment).distance(Point(xy)) < 1e-9 for xy in place.marker_slots
    ]
    assert all(on_face) is (surface is Surface.FACE)
