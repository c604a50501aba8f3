from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.scenario import Scenario
from activeobs.scenario.schema import Surface
from activeobs.world.floorplan import XY, FloorPlan
from activeobs.world.pose import Pose2D, heading, wrap_angle
from activeobs.world.visibility import CameraModel

CAMERA = CameraModel(fov_deg=60.0, range_m=3.0, max_view_angle_deg=60.0)
LONG_CAMERA = CameraModel(fov_deg=60.0, range_m=6.0, max_view_angle_deg=60.0)
SHELF_A_MIDDLE: XY = (0.4, 4.0)


def facing(xy: XY, target: XY) -> Pose2D:
    return Pose2D(xy[0], xy[1], heading(xy, target))


def test_marker_in_front_is_seen(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")
    assert shelf.marker_slots[2] == pytest.approx(SHELF_A_MIDDLE)
    assert CAMERA.sees_point(facing((2.0, 4.0), SHELF_A_MIDDLE), SHELF_A_MIDDLE, shelf, small_plan)


def test_marker_behind_another_shelf_is_not_seen(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")
    # shelf_b ([3.8, 4.2] x [3, 5]) lies on the straight line from (5, 4) to shelf_a's middle.
    hidden = facing((5.0, 4.0), SHELF_A_MIDDLE)
    assert not LONG_CAMERA.sees_point(hidden, SHELF_A_MIDDLE, shelf, small_plan)
    # From higher up the line of sight passes north of shelf_b: seen.
    clear = facing((5.0, 6.5), SHELF_A_MIDDLE)
    assert LONG_CAMERA.sees_point(clear, SHELF_A_MIDDLE, shelf, small_plan)


def test_marker_seen_edge_on_beyond_the_limit_is_not_seen(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")

    def at_angle(deg: float) -> Pose2D:
        rad = math.radians(deg)
        xy = (SHELF_A_MIDDLE[0] + 2.0 * math.cos(rad), SHELF_A_MIDDLE[1] + 2.0 * math.sin(rad))
        return facing(xy, SHELF_A_MIDDLE)

    assert CAMERA.sees_point(at_angle(55.0), SHELF_A_MIDDLE, shelf, small_plan)
    assert not CAMERA.sees_point(at_angle(65.0), SHELF_A_MIDDLE, shelf, small_plan)
    assert CAMERA.sees_point(at_angle(-55.0), SHELF_A_MIDDLE, shelf, small_plan)
    assert not CAMERA.sees_point(at_angle(-65.0), SHELF_A_MIDDLE, shelf, small_plan)


def test_shelf_marker_not_seen_from_behind_its_shelf(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_b")
    marker = shelf.marker_slots[2]  # on the east face at x = 4.2
    assert CAMERA.sees_point(facing((5.5, 4.0), marker), marker, shelf, small_plan)
    assert not CAMERA.sees_point(facing((3.0, 4.0), marker), marker, shelf, small_plan)
    wide = CameraModel(fov_deg=60.0, range_m=3.0, max_view_angle_deg=90.0)
    assert not wide.sees_point(facing((3.0, 4.0), marker), marker, shelf, small_plan)


def test_out_of_field_of_view_is_not_seen(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")
    towards = heading((2.0, 4.0), SHELF_A_MIDDLE)
    for offset_deg, seen in (
        (0.0, True),
        (29.0, True),
        (-29.0, True),
        (31.0, False),
        (-31.0, False),
        (90.0, False),
    ):
        pose = Pose2D(2.0, 4.0, towards + math.radians(offset_deg))
        assert CAMERA.sees_point(pose, SHELF_A_MIDDLE, shelf, small_plan) is seen, offset_deg


def test_out_of_range_is_not_seen(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")
    assert CAMERA.sees_point(facing((3.3, 4.0), SHELF_A_MIDDLE), SHELF_A_MIDDLE, shelf, small_plan)
    assert not CAMERA.sees_point(
        facing((3.5, 4.0), SHELF_A_MIDDLE), SHELF_A_MIDDLE, shelf, small_plan
    )


def test_table_markers_are_seen_from_any_side_but_not_through_walls(
    small_plan: FloorPlan,
) -> None:
    table = small_plan.place("table_a")  # [7.4, 8.6] x [1.1, 1.9], face north
    marker = table.marker_slots[1]
    assert CAMERA.sees_point(facing((8.0, 3.5), marker), marker, table, small_plan)  # front
    assert CAMERA.sees_point(facing((8.0, 0.4), marker), marker, table, small_plan)  # back
    assert CAMERA.sees_point(facing((9.5, 1.5), marker), marker, table, small_plan)  # side
    # The partition wall at x = 6.5 (y 0 to 2.5) stands between (5.5, 1.5) and the table.
    assert not CAMERA.sees_point(facing((5.5, 1.5), marker), marker, table, small_plan)
    assert CAMERA.covers(facing((8.0, 3.5), table.look_at_xy), table, small_plan)


def test_covers_needs_every_slot(small_plan: FloorPlan) -> None:
    shelf = small_plan.place("shelf_a")
    near = facing((0.9, 4.0), SHELF_A_MIDDLE)  # 0.5 m away: the outer slots fall outside FOV
    visible = CAMERA.visible_slots(near, shelf, small_plan)
    assert visible[2] and not all(visible)
    assert not CAMERA.covers(near, shelf, small_plan)
    assert CAMERA.covers(facing((2.0, 4.0), SHELF_A_MIDDLE), shelf, small_plan)


@settings(max_examples=100, deadline=None)
@given(
    x=st.floats(0.5, 9.5),
    y=st.floats(0.5, 7.5),
    yaw=st.floats(-math.pi, math.pi),
    slot=st.integers(0, 4),
)
def test_a_seen_marker_satisfies_every_geometric_limit(
    small_plan: FloorPlan, x: float, y: float, yaw: float, slot: int
) -> None:
    shelf = small_plan.place("shelf_b")
    marker = shelf.marker_slots[slot]
    pose = Pose2D(x, y, yaw)
    if not CAMERA.sees_point(pose, marker, shelf, small_plan):
        return
    distance_m = math.dist(pose.xy(), marker)
    assert distance_m <= 3.0 + 1e-9
    assert abs(wrap_angle(heading(pose.xy(), marker) - yaw)) <= math.radians(30.0) + 1e-9
    view_rad = math.acos((pose.x_m - marker[0]) / distance_m)  # normal is +x
    assert view_rad <= math.radians(60.0) + 1e-9


def test_camera_rejects_bad_parameters() -> None:
    with pytest.raises(ValueError, match="fov_deg"):
        CameraModel(0.0, 3.0, 60.0)
    with pytest.raises(ValueError, match="max_view_angle_deg"):
        CameraModel(60.0, 3.0, 95.0)


def test_surface_and_occlusion_come_from_the_place_type(
    make_small_room: Callable[..., Scenario],
) -> None:
    # shelf_b becomes a dock: objects on its top, and it still blocks the camera.
    types = {"dock": {"slots": 3, "occludes": True, "surface": "top"}}
    base = make_small_room()
    places = [p.model_dump() for p in base.world.places]
    places[1] |= {"type": "dock"}
    world = base.world.model_dump() | {"places": places}
    world["place_types"] = world["place_types"] | types
    plan = FloorPlan.from_scenario(make_small_room(world=world))
    dock = plan.place("shelf_b")
    assert (dock.surface, dock.blocks_view) == (Surface.TOP, True)
    marker = dock.marker_slots[1]  # the middle of its top, (4.0, 4.0)
    # A top is seen from any side, behind its face too, and the dock does not hide its own top.
    assert CAMERA.sees_point(facing((2.5, 4.0), marker), marker, dock, plan)
    assert CAMERA.sees_point(facing((5.5, 4.0), marker), marker, dock, plan)
    # It still hides shelf_a from the east.
    shelf_a = plan.place("shelf_a")
    hidden = facing((5.0, 4.0), SHELF_A_MIDDLE)
    assert not LONG_CAMERA.sees_point(hidden, SHELF_A_MIDDLE, shelf_a, plan)


def test_a_place_that_does_not_occlude_hides_nothing(
    make_small_room: Callable[..., Scenario],
) -> None:
    base = make_small_room()
    places = [p.model_dump() for p in base.world.places]
    places[1] |= {"occludes": False}  # shelf_b, still a shelf with a face surface
    world = base.world.model_dump() | {"places": places}
    plan = FloorPlan.from_scenario(make_small_room(world=world))
    shelf_a, shelf_b = plan.place("shelf_a"), plan.place("shelf_b")
    assert LONG_CAMERA.sees_point(facing((5.0, 4.0), SHELF_A_MIDDLE), SHELF_A_MIDDLE, shelf_a, plan)
    # Its own face markers still need a view from in front.
    marker = shelf_b.marker_slots[2]
    assert CAMERA.sees_point(facing((5.5, 4.0), marker), marker, shelf_b, plan)
    assert not CAMERA.sees_point(facing((3.0, 4.0), marker), marker, shelf_b, plan)


@pytest.mark.parametrize(
    "camera",
    [
        CameraModel(fov_deg=60.0, range_m=3.0, max_view_angle_deg=60.0),
        CameraModel(fov_deg=120.0, range_m=2.0, max_view_angle_deg=45.0),
        CameraModel(fov_deg=360.0, range_m=4.0, max_view_angle_deg=85.0),
    ],
)
def test_batched_coverage_equals_one_by_one(library_plan: FloorPlan, camera: CameraModel) -> None:
    rng = np.random.default_rng(17)
    for place in library_plan.places.values():
        cx, cy = place.look_at_xy
        poses = [
            Pose2D(float(x), float(y), float(yaw))
            for x, y, yaw in zip(
                rng.uniform(cx - 4.0, cx + 4.0, 150),
                rng.uniform(cy - 4.0, cy + 4.0, 150),
                rng.uniform(-math.pi, math.pi, 150),
                strict=True,
            )
        ]
        # Facing the place, as viewpoints do, so that some poses do cover it.
        poses += [Pose2D(p.x_m, p.y_m, heading(p.xy(), place.look_at_xy)) for p in poses]
        batched = camera.covers_many(poses, place, library_plan).tolist()
        assert batched == [camera.covers(p, place, library_plan) for p in poses]
        assert any(batched)
