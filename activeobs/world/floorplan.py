"""The static floor plan: room, walls and the places objects lie on.

This is the map the robot legitimately knows. It holds no object positions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from activeobs.scenario.schema import Place as PlaceSpec
from activeobs.scenario.schema import Scenario, Side, Surface, Wall, World
from activeobs.world.pose import Pose2D, heading

XY = tuple[float, float]

SLOT_INSET_M = 0.15

_NORMALS: Mapping[Side, XY] = MappingProxyType(
    {
        Side.NORTH: (0.0, 1.0),
        Side.SOUTH: (0.0, -1.0),
        Side.EAST: (1.0, 0.0),
        Side.WEST: (-1.0, 0.0),
    }
)


@dataclass(frozen=True)
class Place:
    """A place objects lie on (along its face or on its top), with where to stand and where to
    look.

    `face_segment` runs along the accessible side in increasing x (north/south faces) or
    increasing y (east/west faces); `marker_slots` follow the same order. Objects lie along the
    face (`surface` face) or on the top's centre line (`surface` top).
    """

    name: str
    type: str
    surface: Surface
    polygon: Polygon
    face: Side
    face_segment: tuple[XY, XY]
    normal_xy: XY
    access_pose: Pose2D
    marker_slots: tuple[XY, ...]
    blocks_view: bool

    @property
    def face_center_xy(self) -> XY:
        (x1, y1), (x2, y2) = self.face_segment
        return ((x1 + x2) / 2.0, (y1 + y2) / 2.0)

    @property
    def look_at_xy(self) -> XY:
        """Where a scan aims: the centre of the marker slots.

        For a face surface that is the face centre; for a top surface the top's centre, where
        its markers lie.
        """
        xs = [p[0] for p in self.marker_slots]
        ys = [p[1] for p in self.marker_slots]
        return (sum(xs) / len(xs), sum(ys) / len(ys))


@dataclass(frozen=True)
class Obstacle:
    """Something the robot cannot drive through: a place or a wall."""

    name: str
    polygon: Polygon
    blocks_view: bool


def slot_fill_order(count: int) -> tuple[int, ...]:
    """Slot indices from the middle outwards: the order objects fill a place in.

    The middle is what a scan from the access pose sees best.
    """
    middle = (count - 1) / 2.0
    return tuple(sorted(range(count), key=lambda i: (abs(i - middle), i)))


def _face_geometry(item: PlaceSpec) -> tuple[tuple[XY, XY], XY, float]:
    """The face segment, the outward unit normal and the half depth (centre to face)."""
    cx, cy = item.center
    half_x, half_y = item.size_m[0] / 2.0, item.size_m[1] / 2.0
    normal = _NORMALS[item.face]
    if item.face in (Side.EAST, Side.WEST):
        x = cx + normal[0] * half_x
        return ((x, cy - half_y), (x, cy + half_y)), normal, half_x
    y = cy + normal[1] * half_y
    return ((cx - half_x, y), (cx + half_x, y)), normal, half_y


def _slots_along(a: XY, b: XY, count: int) -> tuple[XY, ...]:
    """`count` points evenly along a-b, inset from both ends (all at the middle if too short)."""
    length_m = math.dist(a, b)
    if length_m <= 2.0 * SLOT_INSET_M:
        fractions = np.full(count, 0.5)
    else:
        inset = SLOT_INSET_M / length_m
        fractions = np.linspace(inset, 1.0 - inset, count)
    return tuple(
        (float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1]))) for f in fractions
    )


def _make_place(item: PlaceSpec, world: World, access_distance_m: float) -> Place:
    """`access_distance_m`: robot radius plus standoff, measured from the face."""
    cx, cy = item.center
    polygon = box(
        cx - item.size_m[0] / 2.0,
        cy - item.size_m[1] / 2.0,
        cx + item.size_m[0] / 2.0,
        cy + item.size_m[1] / 2.0,
    )
    face_segment, normal, half_depth_m = _face_geometry(item)
    reach_m = half_depth_m + access_distance_m
    access_xy = (cx + normal[0] * reach_m, cy + normal[1] * reach_m)
    access_pose = Pose2D(access_xy[0], access_xy[1], heading(access_xy, (cx, cy)))
    surface = world.surface_of(item)
    if surface is Surface.FACE:
        slots = _slots_along(face_segment[0], face_segment[1], world.slots_of(item))
    else:
        # The top's centre line, parallel to the face: the face shifted to the centre.
        (x1, y1), (x2, y2) = face_segment
        shift_x, shift_y = -normal[0] * half_depth_m, -normal[1] * half_depth_m
        a = (x1 + shift_x, y1 + shift_y)
        b = (x2 + shift_x, y2 + shift_y)
        slots = _slots_along(a, b, world.slots_of(item))
    return Place(
        name=item.name,
        type=item.type,
        surface=surface,
        polygon=polygon,
        face=item.face,
        face_segment=face_segment,
        normal_xy=normal,
        access_pose=access_pose,
        marker_slots=slots,
        blocks_view=world.occludes(item),
    )


def _wall_polygon(wall: Wall) -> Polygon:
    # Square caps close the corner where two walls meet.
    shape = LineString([wall.start, wall.end]).buffer(
        wall.thickness_m / 2.0, cap_style="square", join_style="mitre"
    )
    assert isinstance(shape, Polygon)
    return shape


class FloorPlan:
    """Room, walls and places of a scenario. Immutable after construction."""

    def __init__(
        self,
        room: Polygon,
        walls: tuple[Polygon, ...],
        places: Mapping[str, Place],
        start_pose: Pose2D,
        door_segment: tuple[XY, XY] | None = None,
    ) -> None:
        self._room = room
        self._walls = walls
        self._places = MappingProxyType(dict(places))
        self._start_pose = start_pose
        self._door_segment = door_segment
        wall_obstacles = tuple(
            Obstacle(f"wall_{i + 1}", polygon, blocks_view=True) for i, polygon in enumerate(walls)
        )
        place_obstacles = tuple(
            Obstacle(p.name, p.polygon, p.blocks_view) for p in self._places.values()
        )
        self._obstacles = place_obstacles + wall_obstacles
        self._access_xy = np.array(
            [p.access_pose.xy() for p in self._places.values()], dtype=float
        ).reshape(-1, 2)
        self._place_names = tuple(self._places)
        self._view_blockers = tuple(o for o in self._obstacles if o.blocks_view)
        self._view_blocker_index = shapely.STRtree([o.polygon for o in self._view_blockers])

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> FloorPlan:
        room_spec = scenario.world.room
        robot = scenario.robot
        access_distance_m = robot.standoff_m + robot.radius_m
        world = scenario.world
        places = {p.name: _make_place(p, world, access_distance_m) for p in world.places}
        door: tuple[XY, XY] | None = None
        if room_spec.door_x_m is not None:
            half_door_m = room_spec.door_width_m / 2.0
            door = (
                (room_spec.door_x_m - half_door_m, 0.0),
                (room_spec.door_x_m + half_door_m, 0.0),
            )
        start = robot.start
        return cls(
            room=box(0.0, 0.0, room_spec.width_m, room_spec.height_m),
            walls=tuple(_wall_polygon(w) for w in scenario.world.walls),
            places=places,
            start_pose=Pose2D(start.x_m, start.y_m, math.radians(start.yaw_deg)),
            door_segment=door,
        )

    @property
    def room(self) -> Polygon:
        return self._room

    @property
    def walls(self) -> tuple[Polygon, ...]:
        return self._walls

    @property
    def places(self) -> Mapping[str, Place]:
        """Every place, in scenario order."""
        return self._places

    @property
    def start_pose(self) -> Pose2D:
        return self._start_pose

    @property
    def door_segment(self) -> tuple[XY, XY] | None:
        """The door on the south wall, for drawing. The robot never leaves the room."""
        return self._door_segment

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """Places (scenario order) then walls (named wall_1, wall_2, ...)."""
        return self._obstacles

    def place(self, name: str) -> Place:
        try:
            return self._places[name]
        except KeyError:
            known = ", ".join(self._places)
            raise KeyError(f"unknown place {name!r} (known: {known})") from None

    def access_pose(self, name: str) -> Pose2D:
        """Where the robot stands to work at place `name` (`PlacePoses`)."""
        return self.place(name).access_pose

    def place_at(self, xy: XY, tol_m: float) -> str | None:
        """The place whose access pose is nearest to `xy`, if it is within `tol_m`."""
        if not self._place_names:
            return None
        dist_m = np.hypot(self._access_xy[:, 0] - xy[0], self._access_xy[:, 1] - xy[1])
        best = int(np.argmin(dist_m))
        return self._place_names[best] if dist_m[best] <= tol_m else None

    def view_blocker_between(self, a_xy: XY, b_xy: XY, *, exclude: str | None = None) -> str | None:
        """The first view-blocking obstacle whose interior the segment a-b crosses, if any.

        Touching an obstacle's boundary (grazing a corner or an edge) does not block.
        `exclude` names an obstacle to ignore.
        """
        segment = LineString([a_xy, b_xy])
        for index in sorted(int(i) for i in self._view_blocker_index.query(segment)):
            obstacle = self._view_blockers[index]
            if obstacle.name == exclude:
                continue
            if shapely.relate_pattern(segment, obstacle.polygon, "T********"):
                return obstacle.name
        return None
