"""Geometric checks: places, walls, the door, the start pose, access poses, reachability."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from activeobs.core.errors import ScenarioError
from activeobs.scenario import Scenario, load_scenario
from activeobs.scenario.layout_checks import AREA_TOL_M2, access_point, check_layout
from activeobs.scenario.schema import Place, Side, StartPose


def _error(variant) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    return caught.value


def test_overlapping_places(make_variant) -> None:
    variant = make_variant(("center: [4.5, 1.0]", "center: [3.0, 3.4]"))
    problem = variant.problem(
        _error(variant), variant.line_of("center: [3.0, 3.4]"), "world.places[2].center"
    )
    # table_a spans y 3.1..3.7 and x 2.5..3.5; shelf_b spans y 3.6..4.0 and x 2.4..3.6.
    assert problem.endswith(
        "table_a overlaps shelf_b (world.places[1]) by 0.1 m²; expected places not to overlap"
    )


def test_touching_places_are_fine(make_variant) -> None:
    # table_a's top edge at y 1.3 touches a new table's bottom edge.
    variant = make_variant(
        (
            "robot:\n",
            "    - {name: table_b, type: table, center: [4.5, 1.6], size_m: [1.0, 0.6], "
            "face: east}\nrobot:\n",
        ),
    )
    error = _error(variant)
    assert not [p for p in error.problems if "overlaps" in p]
    # The only problem: table_a's access pose, north of it, is now against table_b.
    assert [p.split(": ", 2)[2] for p in error.problems] == [
        "table_a faces north, but its access pose (4.50, 2.00) is 0.10 m from table_b; "
        "expected at least robot.radius_m = 0.3 m"
    ]


def test_place_outside_the_room(make_variant) -> None:
    variant = make_variant(("center: [0.2, 2.0]", "center: [0.1, 2.0]"))
    problem = variant.problem(
        _error(variant), variant.line_of("center: [0.1, 2.0]"), "world.places[0].center"
    )
    assert problem.endswith(
        "expected shelf_a inside the room (x 0..6 m, y 0..4 m), but it spans "
        "x -0.1..0.3 m, y 1.4..2.6 m"
    )


def test_place_overlapping_a_wall(make_variant) -> None:
    variant = make_variant(
        ("  places:\n", "  walls:\n    - {start: [4.5, 0.0], end: [4.5, 1.5]}\n  places:\n")
    )
    error = _error(variant)
    problem = variant.problem(
        error, variant.line_of("center: [4.5, 1.0]"), "world.places[2].center"
    )
    assert problem.endswith(
        "table_a overlaps world.walls[0] by 0.06 m²; expected places clear of walls"
    )


def test_wall_outside_the_room_and_zero_length_wall(make_variant) -> None:
    variant = make_variant(
        (
            "  places:\n",
            "  walls:\n    - {start: [1.0, 3.0], end: [1.0, 5.0]}\n"
            "    - {start: [2.0, 2.0], end: [2.0, 2.0]}\n  places:\n",
        )
    )
    error = _error(variant)
    assert variant.problem(error, variant.line_of("end: [1.0, 5.0]"), "world.walls[0]").endswith(
        "wall is not inside the room (x 0..6 m, y 0..4 m)"
    )
    assert variant.problem(error, variant.line_of("end: [2.0, 2.0]"), "world.walls[1]").endswith(
        "expected a wall of positive length, start equals end"
    )


def test_start_pose_inside_a_shelf(make_variant) -> None:
    variant = make_variant(("    x_m: 3.0\n    y_m: 1.5", "    x_m: 0.2\n    y_m: 2.0"))
    problem = variant.problem(_error(variant), variant.line_of("  start:"), "robot.start")
    assert problem.endswith("the start pose (0.20, 2.00) is inside shelf_a")


def test_start_pose_too_close_to_a_place(make_variant) -> None:
    variant = make_variant(("    x_m: 3.0\n    y_m: 1.5", "    x_m: 0.6\n    y_m: 2.0"))
    problem = variant.problem(_error(variant), variant.line_of("  start:"), "robot.start")
    assert problem.endswith(
        "the start pose (0.60, 2.00) is 0.20 m from shelf_a; expected at least "
        "robot.radius_m = 0.3 m"
    )


def test_start_pose_outside_the_room(make_variant) -> None:
    variant = make_variant(("    y_m: 1.5", "    y_m: -1.0"))
    problem = variant.problem(_error(variant), variant.line_of("  start:"), "robot.start")
    assert problem.endswith("the start pose (3.00, -1.00) is outside the room (x 0..6 m, y 0..4 m)")


def test_start_pose_against_the_outer_wall(make_variant) -> None:
    variant = make_variant(("    y_m: 1.5", "    y_m: 0.1"))
    problem = variant.problem(_error(variant), variant.line_of("  start:"), "robot.start")
    assert problem.endswith(
        "the start pose (3.00, 0.10) is 0.10 m from the room's outer wall; expected at least "
        "robot.radius_m = 0.3 m"
    )


def test_access_pose_outside_the_room(make_variant) -> None:
    variant = make_variant(("      face: east", "      face: west"))
    problem = variant.problem(
        _error(variant), variant.line_of("face: west"), "world.places[0].face"
    )
    assert problem.endswith(
        "shelf_a faces west, but its access pose (-0.70, 2.00) is outside the room "
        "(x 0..6 m, y 0..4 m)"
    )


def test_access_pose_blocked_by_another_place(make_variant) -> None:
    variant = make_variant(
        (
            "robot:\n",
            "    - {name: table_b, type: table, center: [1.3, 2.0], size_m: [0.4, 0.4], "
            "face: east}\nrobot:\n",
        ),
    )
    error = _error(variant)
    problem = variant.problem(error, variant.line_of("      face: east"), "world.places[0].face")
    assert problem.endswith(
        "shelf_a faces east, but its access pose (1.10, 2.00) is inside table_b"
    )


def test_access_pose_cut_off_by_a_wall(make_variant) -> None:
    variant = make_variant(
        ("  places:\n", "  walls:\n    - {start: [2.0, 0.0], end: [2.0, 4.0]}\n  places:\n")
    )
    problem = variant.problem(
        _error(variant), variant.line_of("      face: east"), "world.places[0].face"
    )
    assert problem.endswith(
        "the access pose of shelf_a (1.10, 2.00) cannot be reached from the start pose; "
        "expected a passage at least 0.6 m wide (the robot's diameter)"
    )


def test_passage_narrower_than_the_robot(make_variant) -> None:
    # A wall with a 0.5 m gap at the top: the 0.6 m robot cannot pass.
    variant = make_variant(
        ("  places:\n", "  walls:\n    - {start: [2.0, 0.0], end: [2.0, 3.5]}\n  places:\n")
    )
    assert any("shelf_a (1.10, 2.00) cannot be reached" in p for p in _error(variant).problems)
    wider = make_variant(
        ("  places:\n", "  walls:\n    - {start: [2.0, 0.0], end: [2.0, 2.8]}\n  places:\n"),
        name="wider.yaml",
    )
    assert load_scenario(wider.path).world.walls[0].end == (2.0, 2.8)


def test_door_must_fit_in_the_south_wall(make_variant) -> None:
    variant = make_variant(("    height_m: 4.0", "    height_m: 4.0\n    door_x_m: 5.8"))
    problem = variant.problem(_error(variant), variant.line_of("door_x_m"), "world.room.door_x_m")
    assert problem.endswith(
        "expected the door centre between 0.6 and 5.4 m so that a 1.2 m door fits in the south "
        "wall, got 5.8"
    )


def test_access_point_is_in_front_of_the_face_centre(tiny_scenario: Scenario) -> None:
    robot = tiny_scenario.robot  # radius 0.3, default standoff 0.4
    shelf_b = tiny_scenario.world.place_named("shelf_b")  # centre (3.0, 3.8), depth 0.4, south
    assert access_point(shelf_b, robot) == pytest.approx((3.0, 3.8 - 0.2 - 0.4 - 0.3))


def _with_place(scenario: Scenario, extra: Place) -> Scenario:
    world = scenario.world.model_copy(update={"places": (*scenario.world.places, extra)})
    return scenario.model_copy(update={"world": world})


def _overlap_m(a0: float, a1: float, b0: float, b1: float) -> float:
    return max(min(a1, b1) - max(a0, b0), 0.0)


@settings(max_examples=80, deadline=None)
@given(
    x=st.floats(0.3, 5.7),
    y=st.floats(0.3, 3.7),
    sx=st.floats(0.1, 1.5),
    sy=st.floats(0.1, 1.5),
)
def test_overlap_is_reported_exactly_when_rectangles_overlap(
    tiny_scenario: Scenario, x: float, y: float, sx: float, sy: float
) -> None:
    extra = Place(name="table_x", type="table", center=(x, y), size_m=(sx, sy), face=Side.NORTH)
    problems = check_layout(_with_place(tiny_scenario, extra))
    loc = ("world", "places", len(tiny_scenario.world.places), "center")
    reported = {
        p.message.split(" overlaps ")[1].split(" ")[0]
        for p in problems
        if p.loc == loc and " overlaps " in p.message
    }
    # Independent oracle: the overlap of axis-aligned rectangles is the product of the overlaps
    # of their intervals; touching (zero area) is allowed.
    expected = set()
    for item in tiny_scenario.world.places:
        (cx, cy), (wx, wy) = item.center, item.size_m
        area_m2 = _overlap_m(x - sx / 2, x + sx / 2, cx - wx / 2, cx + wx / 2) * _overlap_m(
            y - sy / 2, y + sy / 2, cy - wy / 2, cy + wy / 2
        )
        assume(abs(area_m2 - AREA_TOL_M2) > 1e-12)  # too close to the tolerance to call
        if area_m2 > AREA_TOL_M2:
            expected.add(item.name)
    assert reported == expected


def _rect_distance(px: float, py: float, item: Place) -> float:
    (cx, cy), (wx, wy) = item.center, item.size_m
    dx = max(abs(px - cx) - wx / 2, 0.0)
    dy = max(abs(py - cy) - wy / 2, 0.0)
    return math.hypot(dx, dy)


@settings(max_examples=80, deadline=None)
@given(x=st.floats(0.01, 5.99), y=st.floats(0.01, 3.99))
def test_start_problems_exactly_when_the_robot_does_not_fit(
    tiny_scenario: Scenario, x: float, y: float
) -> None:
    scenario = tiny_scenario.model_copy(
        update={"robot": tiny_scenario.robot.model_copy(update={"start": StartPose(x_m=x, y_m=y)})}
    )
    radius = scenario.robot.radius_m
    clearance = min(
        min(x, 6.0 - x, y, 4.0 - y),
        *(_rect_distance(x, y, f) for f in scenario.world.places),
    )
    if abs(clearance - radius) < 1e-6:
        return  # on the boundary: either answer is right
    start_problems = [p for p in check_layout(scenario) if p.loc == ("robot", "start")]
    assert bool(start_problems) == (clearance < radius)
