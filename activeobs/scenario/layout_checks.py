"""Geometric checks of a scenario's world: places, walls, the start pose, access poses.

All shapes are shapely polygons in the map frame (metres, origin at the south-west corner).
Touching is allowed; overlapping by more than `AREA_TOL_M2` is not.

The access pose of a place is where the robot stands to pick or place: in front of the
centre of its accessible side, at half its depth + `standoff_m` + `radius_m` from its centre
(the same definition as `activeobs.world.floorplan`, which needs the scenario to be valid first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry import LineString, Point, Polygon, box

from activeobs.scenario.problems import Problem
from activeobs.scenario.schema import Place, Robot, Scenario, Side, Surface, Wall

AREA_TOL_M2 = 1e-9
DIST_TOL_M = 1e-9

_NORMALS: dict[Side, tuple[float, float]] = {
    Side.NORTH: (0.0, 1.0),
    Side.SOUTH: (0.0, -1.0),
    Side.EAST: (1.0, 0.0),
    Side.WEST: (-1.0, 0.0),
}


def place_polygon(item: Place) -> Polygon:
    cx, cy = item.center
    sx, sy = item.size_m
    return box(cx - sx / 2.0, cy - sy / 2.0, cx + sx / 2.0, cy + sy / 2.0)


def wall_polygon(wall: Wall) -> Polygon:
    """The wall's footprint: its centre line thickened, square ends flush with its endpoints."""
    line = LineString([wall.start, wall.end])
    return line.buffer(wall.thickness_m / 2.0, cap_style="flat")


def access_point(item: Place, robot: Robot) -> tuple[float, float]:
    nx, ny = _NORMALS[item.face]
    half_depth = item.size_m[0] / 2.0 if nx else item.size_m[1] / 2.0
    reach = half_depth + robot.standoff_m + robot.radius_m
    return (item.center[0] + nx * reach, item.center[1] + ny * reach)


@dataclass(frozen=True)
class _Obstacle:
    label: str  # how a message names it: "shelf_1" or "world.walls[0]"
    polygon: Polygon


def check_layout(scenario: Scenario) -> list[Problem]:
    """Every geometric problem of the world and the robot's start, in a fixed order."""
    room = box(0.0, 0.0, scenario.world.room.width_m, scenario.world.room.height_m)
    problems = _check_door(scenario)
    walls: list[_Obstacle] = []
    for index, wall in enumerate(scenario.world.walls):
        loc = ("world", "walls", index)
        if wall.start == wall.end:
            problems.append(Problem(loc, "expected a wall of positive length, start equals end"))
            continue
        polygon = wall_polygon(wall)
        if polygon.difference(room).area > AREA_TOL_M2:
            problems.append(Problem(loc, f"wall is not inside the room ({_room_extent(room)})"))
        walls.append(_Obstacle(f"world.walls[{index}]", polygon))
    obstacles = _Obstacles(scenario, walls)
    problems += _check_places(scenario, room, obstacles)
    start_problems = _check_start(scenario, room, obstacles)
    problems += start_problems
    problems += _check_access(scenario, room, obstacles, check_reach=not start_problems)
    problems += _check_camera(scenario)
    return problems


def _slot_span_m(scenario: Scenario, item: Place) -> float:
    """How far apart the outermost marker slots of a place are (as activeobs.world.floorplan
    lays them out: along the face, inset from its ends)."""
    from activeobs.world.floorplan import SLOT_INSET_M

    length_m = item.size_m[1] if item.face in (Side.EAST, Side.WEST) else item.size_m[0]
    if scenario.world.slots_of(item) < 2 or length_m <= 2.0 * SLOT_INSET_M:
        return 0.0
    return length_m - 2.0 * SLOT_INSET_M


def camera_reach_needed_m(scenario: Scenario, item: Place) -> float:
    """The least camera range from which one view takes in every marker slot of `item`: the
    slots must fit in the field of view and, on a face, within the maximum viewing angle. No
    viewpoint can exist beyond it, so an observation of the place could never be made."""
    camera = scenario.camera
    half_rad = math.radians(camera.fov_deg) / 2.0
    if scenario.world.surface_of(item) is Surface.FACE:
        half_rad = min(half_rad, math.radians(camera.max_view_angle_deg))
    if half_rad >= math.pi / 2.0:
        return 0.0
    return (_slot_span_m(scenario, item) / 2.0) / math.sin(half_rad)


def _check_camera(scenario: Scenario) -> list[Problem]:
    """Every place can be taken in by one view of the camera from within its range."""
    range_m = scenario.camera.range_m
    short = [
        (item, camera_reach_needed_m(scenario, item))
        for item in scenario.world.places
        if camera_reach_needed_m(scenario, item) > range_m + DIST_TOL_M
    ]
    if not short:
        return []
    item, needed_m = max(short, key=lambda pair: pair[1])
    others = f" (and {len(short) - 1} other place(s))" if len(short) > 1 else ""
    camera = scenario.camera
    return [
        Problem(
            ("camera", "range_m"),
            f"the camera cannot take in all marker slots of {item.name}{others} in one view: "
            f"with fov_deg {camera.fov_deg:g} and max_view_angle_deg "
            f"{camera.max_view_angle_deg:g} it would need a range of {needed_m:.2f} m, and "
            f"range_m is {range_m:g} m; expected a wider fov_deg or max_view_angle_deg, a longer "
            "range_m, or fewer slots",
        )
    ]


def _room_extent(room: Polygon) -> str:
    x0, y0, x1, y1 = room.bounds
    return f"x {x0:g}..{x1:g} m, y {y0:g}..{y1:g} m"


def _check_door(scenario: Scenario) -> list[Problem]:
    room = scenario.world.room
    if room.door_x_m is None:
        return []
    half_m = room.door_width_m / 2.0
    if half_m <= room.door_x_m <= room.width_m - half_m:
        return []
    return [
        Problem(
            ("world", "room", "door_x_m"),
            f"expected the door centre between {half_m:g} and {room.width_m - half_m:g} m so "
            f"that a {room.door_width_m:g} m door fits in the south wall, got {room.door_x_m:g}",
        )
    ]


def _check_places(scenario: Scenario, room: Polygon, obstacles: _Obstacles) -> list[Problem]:
    problems: list[Problem] = []
    items = scenario.world.places
    polygons = [o.polygon for o in obstacles.places]
    walls = obstacles.walls
    tree = shapely.STRtree(polygons)
    wall_tree = shapely.STRtree([w.polygon for w in walls])
    for index, (item, polygon) in enumerate(zip(items, polygons, strict=True)):
        loc = ("world", "places", index, "center")
        if polygon.difference(room).area > AREA_TOL_M2:
            x0, y0, x1, y1 = polygon.bounds
            problems.append(
                Problem(
                    loc,
                    f"expected {item.name} inside the room ({_room_extent(room)}), "
                    f"but it spans x {x0:g}..{x1:g} m, y {y0:g}..{y1:g} m",
                )
            )
        # Report each overlapping pair once, on the later item.
        for other in sorted(int(i) for i in tree.query(polygon, predicate="intersects")):
            if other >= index:
                continue
            area_m2 = polygon.intersection(polygons[other]).area
            if area_m2 > AREA_TOL_M2:
                problems.append(
                    Problem(
                        loc,
                        f"{item.name} overlaps {items[other].name} "
                        f"(world.places[{other}]) by {area_m2:.3g} m²; "
                        "expected places not to overlap",
                    )
                )
        for found in sorted(int(i) for i in wall_tree.query(polygon, predicate="intersects")):
            wall = walls[found]
            area_m2 = polygon.intersection(wall.polygon).area
            if area_m2 > AREA_TOL_M2:
                problems.append(
                    Problem(
                        loc,
                        f"{item.name} overlaps {wall.label} by {area_m2:.3g} m²; "
                        "expected places clear of walls",
                    )
                )
    return problems


class _Obstacles:
    """The places and walls, indexed: which are near a point is a tree query, not a scan (a
    world of thousands of places is checked in seconds)."""

    def __init__(self, scenario: Scenario, walls: list[_Obstacle]) -> None:
        self.places = [_Obstacle(f.name, place_polygon(f)) for f in scenario.world.places]
        self.walls = walls
        self.items = self.places + walls
        self._tree = shapely.STRtree([o.polygon for o in self.items])

    def near(self, point: Point, distance_m: float, predicate: str) -> list[_Obstacle]:
        """Obstacles (in order) that cover `point` ("covers") or lie within `distance_m` of
        it ("dwithin")."""
        if predicate == "covers":
            found = self._tree.query(point, predicate="covered_by")
        else:
            found = self._tree.query(point, predicate="dwithin", distance=distance_m)
        return [self.items[int(i)] for i in sorted(int(i) for i in found)]


def _clearance_problems(
    what: str,
    xy: tuple[float, float],
    radius_m: float,
    room: Polygon,
    obstacles: _Obstacles,
    *,
    besides: str | None = None,
) -> list[str]:
    """Why a robot disk centred at `xy` does not fit; empty when it does. The obstacle
    labelled `besides` (the place an access pose belongs to) does not count."""
    point = Point(xy)
    where = f"({xy[0]:.2f}, {xy[1]:.2f})"
    if not room.contains(point):
        return [f"{what} {where} is outside the room ({_room_extent(room)})"]
    inside = [
        f"{what} {where} is inside {o.label}"
        for o in obstacles.near(point, 0.0, "covers")
        if o.label != besides
    ]
    if inside:
        return inside  # being too close to anything else is then beside the point
    reasons: list[str] = []
    edge_m = room.exterior.distance(point)
    if edge_m < radius_m - DIST_TOL_M:
        reasons.append(
            f"{what} {where} is {edge_m:.2f} m from the room's outer wall; expected at least "
            f"robot.radius_m = {radius_m:g} m"
        )
    for obstacle in obstacles.near(point, radius_m, "dwithin"):
        if obstacle.label == besides:
            continue
        gap_m = obstacle.polygon.distance(point)
        if gap_m < radius_m - DIST_TOL_M:
            reasons.append(
                f"{what} {where} is {gap_m:.2f} m from {obstacle.label}; expected at least "
                f"robot.radius_m = {radius_m:g} m"
            )
    return reasons


def _check_start(scenario: Scenario, room: Polygon, obstacles: _Obstacles) -> list[Problem]:
    start = scenario.robot.start
    reasons = _clearance_problems(
        "the start pose",
        (start.x_m, start.y_m),
        scenario.robot.radius_m,
        room,
        obstacles,
    )
    return [Problem(("robot", "start"), reason) for reason in reasons]


def _check_access(
    scenario: Scenario, room: Polygon, obstacles: _Obstacles, *, check_reach: bool
) -> list[Problem]:
    robot = scenario.robot
    free = _start_component(scenario, room, obstacles.items) if check_reach else None
    if free is not None:
        shapely.prepare(free)  # one distance test per place, against a polygon of many holes
    problems: list[Problem] = []
    for index, item in enumerate(scenario.world.places):
        loc = ("world", "places", index, "face")
        xy = access_point(item, robot)
        what = f"{item.name} faces {item.face.value}, but its access pose"
        reasons = _clearance_problems(what, xy, robot.radius_m, room, obstacles, besides=item.name)
        problems += [Problem(loc, reason) for reason in reasons]
        if not reasons and free is not None and not free.dwithin(Point(xy), DIST_TOL_M):
            problems.append(
                Problem(
                    loc,
                    f"the access pose of {item.name} ({xy[0]:.2f}, {xy[1]:.2f}) cannot be "
                    "reached from the start pose; expected a passage at least "
                    f"{2 * robot.radius_m:g} m wide (the robot's diameter)",
                )
            )
    return problems


def _start_component(
    scenario: Scenario, room: Polygon, obstacles: list[_Obstacle]
) -> shapely.Geometry | None:
    """The connected part of the free space (for the robot's centre) holding the start."""
    radius_m = scenario.robot.radius_m
    inflated = shapely.union_all([o.polygon.buffer(radius_m) for o in obstacles])
    free = room.buffer(-radius_m, join_style="mitre").difference(inflated)
    start = Point(scenario.robot.start.x_m, scenario.robot.start.y_m)
    for part in getattr(free, "geoms", [free]):
        if part.distance(start) <= DIST_TOL_M:
            return part
    return None
