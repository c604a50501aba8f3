"""Random libraries, drawn from a seed: the worlds of the randomized benchmark.

`random_library(seed, profile=...)` is a pure function of its arguments: the same seed and
profile give the same `Scenario`, to the byte once dumped with `dump_scenario`. It draws:

- a room (e.g. 8 x 6 m to 30 x 20 m), a door in the south wall (or none), the robot's body,
  speeds and start (inside the door), interior walls (spurs from an outer wall, partitions with a
  doorway), and the camera's geometry and noise (miss and false-positive rates up to ~0.2);
- shelves and tables of random sizes, against a wall or free-standing, facing any side, with a
  random number of slots; placements are rejection-sampled so that passages stay wider than the
  robot, every access pose is clear and reachable, and every place can be covered by one scan
  from in front of it (a shelf no camera pose covers cannot be verified: not a useful world);
- books on shelves (and a few distractors without a task, some on tables), one task per book to
  a table that has room for it, counting what already lies there; readers moving books before
  the run (events at t = 0, which make the matching priors wrong), scripted moves during it, a
  Poisson process in some layouts, and whether readers leave delivered books alone;
- priors of various ages and confidences, none at all in some layouts, some wrong on purpose;
- skill faults (navigation aborts, grasp and place failures, 0 to ~0.1 per attempt, none in
  some layouts), duration jitter, tight or loose behavior limits computed from the layout's real
  travel times, and the scheduler's detour budget and safety margin.

Books whose delivery is asked for start on shelves, and readers move books onto shelves only:
a reader filling a destination table would make a delivery impossible whatever the scheme, and
the capacity check (`check_scenario`) counts only what lies on a table at t = 0.

Every scenario passes `check_scenario`; a draw that does not is redrawn from the same random
stream, so rejection stays deterministic.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from activeobs.domains.library.synthetic import PLACE_TYPES
from activeobs.scenario.checks import check_scenario
from activeobs.scenario.schema import (
    Camera,
    Faults,
    Knowledge,
    MoverEvent,
    Movers,
    PriorFact,
    Robot,
    Room,
    Scenario,
    Scheduling,
    Side,
    Simulation,
    StartPose,
    StochasticMovers,
    Wall,
    World,
    WorldObject,
)
from activeobs.scenario.schema import Place as Furniture
from activeobs.world.floorplan import FloorPlan, Place
from activeobs.world.pose import Pose2D, heading
from activeobs.world.visibility import CameraModel

SHELF, TABLE = "shelf", "table"  # the library's place types

IntRange = tuple[int, int]
FloatRange = tuple[float, float]


@dataclass(frozen=True)
class WorldProfile:
    """The ranges a random library is drawn from. Shares are probabilities per layout."""

    name: str
    width_m: FloatRange = (8.0, 30.0)
    height_m: FloatRange = (6.0, 20.0)
    max_walls: int = 3
    shelves: IntRange = (2, 10)
    tables: IntRange = (1, 6)
    books: IntRange = (3, 12)
    max_distractors: int = 2  # books without a task
    max_noise: float = 0.2  # camera miss probability and false-positive rate
    max_fault: float = 0.1  # per skill attempt
    max_scripted_moves: int = 4  # reader moves during the run
    last_scripted_move_s: float = 900.0
    door_share: float = 0.85
    wall_share: float = 0.6  # layouts with interior walls
    no_prior_share: float = 0.15  # layouts where the robot believes nothing at t = 0
    stochastic_share: float = 0.3  # layouts with a Poisson process of readers
    fault_share: float = 0.6  # layouts with skill faults
    tight_limits_share: float = 0.5

    def __post_init__(self) -> None:
        for what in ("width_m", "height_m", "shelves", "tables", "books"):
            low, high = getattr(self, what)
            if not 0 < low <= high:
                raise ValueError(f"{what}: expected 0 < low <= high, got ({low}, {high})")
        if self.width_m[0] < 6.0 or self.height_m[0] < 5.0:
            raise ValueError("rooms smaller than 6 x 5 m leave no room for the furniture")


DEFAULT_PROFILE = WorldProfile("default")
# Small rooms and few books, for tests and quick looks: a run takes a fraction of a second.
TINY_PROFILE = WorldProfile(
    "tiny",
    width_m=(8.0, 11.0),
    height_m=(6.0, 8.0),
    max_walls=1,
    shelves=(2, 3),
    tables=(1, 2),
    books=(1, 3),
    max_distractors=1,
    max_scripted_moves=1,
    last_scripted_move_s=200.0,
)
PROFILES = {p.name: p for p in (DEFAULT_PROFILE, TINY_PROFILE)}

MAX_ATTEMPTS = 200  # whole-layout redraws before giving up (never reached in practice)
_PLACEMENT_TRIES = 60  # candidate positions per piece of furniture
_CLEAR_M = 0.05  # extra clearance around the robot disk at an access pose
_PASSAGE_EXTRA_M = 0.25  # a passage is the robot's diameter plus this
_SIDES = (Side.NORTH, Side.SOUTH, Side.EAST, Side.WEST)
_NORMALS = {
    Side.NORTH: (0.0, 1.0),
    Side.SOUTH: (0.0, -1.0),
    Side.EAST: (1.0, 0.0),
    Side.WEST: (-1.0, 0.0),
}


def random_library(seed: int, *, profile: WorldProfile = DEFAULT_PROFILE) -> Scenario:
    """A valid random library scenario; the same `seed` and `profile`, the same scenario."""
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    rng = random.Random(seed)
    for _ in range(MAX_ATTEMPTS):
        layout = _draw_layout(rng, profile)
        if layout is None:
            continue
        scenario = _populate(rng, profile, layout, seed)
        if scenario is not None and not check_scenario(scenario):
            return scenario
    raise RuntimeError(f"no valid {profile.name} layout for seed {seed} in {MAX_ATTEMPTS} draws")


# --- drawing helpers ----------------------------------------------------------------------------


def _r(value: float, step: float = 0.01) -> float:
    """Round to a multiple of `step`: short YAML, and the checks see exactly what is dumped."""
    return round(round(value / step) * step, 6)


def _uniform(rng: random.Random, bounds: FloatRange, step: float = 0.01) -> float:
    return _r(rng.uniform(*bounds), step)


def _chance(rng: random.Random, share: float) -> bool:
    return rng.random() < share


def _up_to(rng: random.Random, high: float, *, zero_share: float, step: float = 0.001) -> float:
    """0 with probability `zero_share`, else uniform in (0, high]."""
    if _chance(rng, zero_share):
        return 0.0
    return max(step, _r(rng.uniform(0.0, high), step))


# --- layout -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Layout:
    room: Room
    robot: Robot
    camera: Camera
    walls: tuple[Wall, ...]
    furniture: tuple[Furniture, ...]


@dataclass
class _Placer:
    """What is already placed, and the clearances a new piece of furniture must keep."""

    room: Room
    robot: Robot
    camera: Camera
    walls: list[Wall]
    wall_shapes: list[Polygon]
    door: LineString | None
    furniture: list[Furniture]
    shapes: list[Polygon]
    access: list[Point]

    @property
    def passage_m(self) -> float:
        return 2.0 * self.robot.radius_m + _PASSAGE_EXTRA_M

    @property
    def start(self) -> Point:
        return Point(self.robot.start.x_m, self.robot.start.y_m)

    def room_box(self, inset_m: float = 0.0) -> Polygon:
        w, h = self.room.width_m, self.room.height_m
        return box(inset_m, inset_m, w - inset_m, h - inset_m)

    def fits(self, item: Furniture, *, against_outer: bool, mount: int | None) -> bool:
        shape = _rect(item)
        if not self.room_box().covers(shape):
            return False
        if not against_outer and not self.room_box(self.passage_m).covers(shape):
            return False
        gap_m = self.passage_m
        if any(shape.distance(other) < gap_m for other in self.shapes):
            return False
        for index, wall in enumerate(self.wall_shapes):
            if index == mount:
                if shape.intersection(wall).area > 1e-9:
                    return False
            elif shape.distance(wall) < gap_m:
                return False
        radius_m = self.robot.radius_m
        if shape.distance(self.start) < radius_m + 0.4:
            return False
        if self.door is not None and shape.distance(self.door) < gap_m:
            return False
        if any(shape.distance(point) < radius_m + _CLEAR_M for point in self.access):
            return False
        access = Point(_access_xy(item, self.robot))
        if not self.room_box(radius_m + _CLEAR_M).covers(access):
            return False
        return all(
            access.distance(obstacle) >= radius_m + _CLEAR_M
            for obstacle in (*self.shapes, *self.wall_shapes)
        )

    def add(self, item: Furniture) -> None:
        self.furniture.append(item)
        self.shapes.append(_rect(item))
        self.access.append(Point(_access_xy(item, self.robot)))


def _rect(item: Furniture) -> Polygon:
    (cx, cy), (sx, sy) = item.center, item.size_m
    return box(cx - sx / 2.0, cy - sy / 2.0, cx + sx / 2.0, cy + sy / 2.0)


def _wall_shape(wall: Wall) -> Polygon:
    # Square caps, as the floor plan draws walls: the larger of the two footprints.
    shape = LineString([wall.start, wall.end]).buffer(wall.thickness_m / 2.0, cap_style="square")
    assert isinstance(shape, Polygon)
    return shape


def _access_xy(item: Furniture, robot: Robot) -> tuple[float, float]:
    nx, ny = _NORMALS[item.face]
    half_depth_m = item.size_m[0] / 2.0 if nx else item.size_m[1] / 2.0
    reach_m = half_depth_m + robot.standoff_m + robot.radius_m
    return (item.center[0] + nx * reach_m, item.center[1] + ny * reach_m)


def _draw_layout(rng: random.Random, profile: WorldProfile) -> _Layout | None:
    room, robot = _draw_room_and_robot(rng, profile)
    camera = Camera(
        fov_deg=rng.choice((55.0, 60.0, 70.0, 90.0)),
        range_m=_uniform(rng, (2.5, 4.0), 0.1),
        max_view_angle_deg=rng.choice((50.0, 60.0, 70.0)),
        miss_probability=_up_to(rng, profile.max_noise, zero_share=0.4),
        false_positive_rate=_up_to(rng, profile.max_noise, zero_share=0.5),
    )
    door: LineString | None = None
    if room.door_x_m is not None:
        half_m = room.door_width_m / 2.0
        door = LineString([(room.door_x_m - half_m, 0.0), (room.door_x_m + half_m, 0.0)])
    placer = _Placer(room, robot, camera, [], [], door, [], [], [])
    if profile.max_walls > 0 and _chance(rng, profile.wall_share):
        for _ in range(rng.randint(1, profile.max_walls)):
            _add_wall(rng, placer)
    n_shelves = rng.randint(*_scaled(profile.shelves, room, per_m2=1.0 / 18.0))
    n_tables = rng.randint(*_scaled(profile.tables, room, per_m2=1.0 / 30.0))
    kinds = [SHELF] * n_shelves + [TABLE] * n_tables
    counts = {SHELF: 0, TABLE: 0}
    for kind in kinds:
        name = f"{kind}_{counts[kind] + 1}"
        item = _place_furniture(rng, placer, kind, name)
        if item is not None:
            placer.add(item)
            counts[kind] += 1
    if counts[SHELF] < profile.shelves[0] or counts[TABLE] < 1:
        return None
    # Shelves first, then tables, each numbered in the order they were placed.
    furniture = sorted(placer.furniture, key=lambda f: f.type == TABLE)
    return _Layout(room, robot, camera, tuple(placer.walls), tuple(furniture))


def _scaled(bounds: IntRange, room: Room, *, per_m2: float) -> IntRange:
    """The profile's count range, scaled to what the floor area holds: from half that to all
    of it, so that a large room is not left nearly empty."""
    low, high = bounds
    fits = max(low, min(high, int(room.width_m * room.height_m * per_m2)))
    return (max(low, fits // 2), fits)


def _draw_room_and_robot(rng: random.Random, profile: WorldProfile) -> tuple[Room, Robot]:
    # One size draw for both sides keeps rooms from being long corridors.
    size = rng.random()
    jitter = rng.uniform(-0.2, 0.2)
    width_m = _r(_lerp(profile.width_m, size), 0.5)
    height_m = _r(_lerp(profile.height_m, min(1.0, max(0.0, size + jitter))), 0.5)
    radius_m = _uniform(rng, (0.25, 0.35), 0.05)
    door_x_m: float | None = None
    door_width_m = _uniform(rng, (1.0, 1.6), 0.1)
    if _chance(rng, profile.door_share):
        door_x_m = _uniform(rng, (1.0 + door_width_m / 2.0, width_m - 1.0 - door_width_m / 2.0))
        start = StartPose(x_m=door_x_m, y_m=_r(radius_m + 0.5), yaw_deg=90.0)
    else:
        start = StartPose(
            x_m=_uniform(rng, (1.5, width_m - 1.5)),
            y_m=_uniform(rng, (1.5, height_m - 1.5)),
            yaw_deg=float(rng.choice((0, 90, 180, 270))),
        )
    robot = Robot(
        radius_m=radius_m,
        linear_speed_mps=_uniform(rng, (0.25, 0.5), 0.05),
        angular_speed_radps=_uniform(rng, (0.6, 1.2), 0.1),
        standoff_m=_uniform(rng, (0.3, 0.6), 0.05),
        start=start,
    )
    room = Room(width_m=width_m, height_m=height_m, door_x_m=door_x_m, door_width_m=door_width_m)
    return room, robot


def _lerp(bounds: FloatRange, f: float) -> float:
    return bounds[0] + f * (bounds[1] - bounds[0])


def _add_wall(rng: random.Random, placer: _Placer) -> None:
    """A spur from an outer wall, or a partition across the room with a doorway."""
    w, h = placer.room.width_m, placer.room.height_m
    thickness_m = _uniform(rng, (0.1, 0.3), 0.05)
    vertical = _chance(rng, 0.5)
    length_m, across_m = (h, w) if vertical else (w, h)
    at_m = _r(rng.uniform(0.25, 0.75) * across_m)
    segments: list[tuple[float, float]] = []  # along the wall's axis, from 0 to length_m
    if _chance(rng, 0.5):
        reach_m = _r(rng.uniform(0.3, 0.7) * length_m)
        segments.append((0.0, reach_m) if _chance(rng, 0.5) else (length_m - reach_m, length_m))
    else:
        gap_m = _r(max(rng.uniform(1.2, 2.5), 2.0 * placer.robot.radius_m + 0.6) + thickness_m)
        gap_at_m = _r(rng.uniform(0.0, max(0.0, length_m - gap_m)))
        for a, b in ((0.0, gap_at_m), (gap_at_m + gap_m, length_m)):
            if b - a >= 0.5:
                segments.append((a, b))
    candidates = []
    for a, b in segments:
        if vertical:
            wall = Wall(start=(at_m, a), end=(at_m, b), thickness_m=thickness_m)
        else:
            wall = Wall(start=(a, at_m), end=(b, at_m), thickness_m=thickness_m)
        candidates.append(wall)
    shapes = [_wall_shape(wall) for wall in candidates]
    radius_m = placer.robot.radius_m
    for shape in shapes:
        if shape.distance(placer.start) < radius_m + 0.5:
            return
        if placer.door is not None and shape.distance(placer.door) < 1.0:
            return
        if any(shape.distance(other) < placer.passage_m for other in placer.wall_shapes):
            return
    placer.walls.extend(candidates)
    placer.wall_shapes.extend(shapes)


def _face_length_m(rng: random.Random, kind: str) -> tuple[float, float]:
    """(length along the face, depth) of a new piece of furniture."""
    if kind == SHELF:
        return _uniform(rng, (0.8, 1.8), 0.05), _uniform(rng, (0.3, 0.5), 0.05)
    return _uniform(rng, (0.6, 1.6), 0.05), _uniform(rng, (0.6, 1.2), 0.05)


def _slots(rng: random.Random, kind: str) -> int | None:
    """None (the default capacity) in a third of the cases."""
    if _chance(rng, 1.0 / 3.0):
        return None
    return rng.randint(2, 7) if kind == SHELF else rng.randint(1, 4)


def _capacity(item: Furniture) -> int:
    return item.slots if item.slots is not None else PLACE_TYPES[item.type].slots


def _place_furniture(rng: random.Random, placer: _Placer, kind: str, name: str) -> Furniture | None:
    w, h = placer.room.width_m, placer.room.height_m
    slots = _slots(rng, kind)
    along_m, depth_m = _face_length_m(rng, kind)
    against_share = 0.75 if kind == SHELF else 0.2
    for _ in range(_PLACEMENT_TRIES):
        mode = rng.random()
        mount: int | None = None
        against_outer = False
        if mode < against_share:
            # Back against an outer wall, facing into the room.
            against_outer = True
            face = rng.choice(_SIDES)
            nx, ny = _NORMALS[face]
            if nx:
                size = (depth_m, along_m)
                x = depth_m / 2.0 if nx > 0 else w - depth_m / 2.0
                y = _r(rng.uniform(along_m / 2.0, h - along_m / 2.0))
            else:
                size = (along_m, depth_m)
                y = depth_m / 2.0 if ny > 0 else h - depth_m / 2.0
                x = _r(rng.uniform(along_m / 2.0, w - along_m / 2.0))
        elif placer.walls and mode < against_share + 0.15:
            # Back against an interior wall.
            mount = rng.randrange(len(placer.walls))
            wall = placer.walls[mount]
            offset_m = wall.thickness_m / 2.0 + depth_m / 2.0
            sign = rng.choice((-1.0, 1.0))
            if wall.start[0] == wall.end[0]:  # vertical wall
                face = Side.EAST if sign > 0 else Side.WEST
                size = (depth_m, along_m)
                lo, hi = sorted((wall.start[1], wall.end[1]))
                if hi - lo < along_m:
                    continue
                x = wall.start[0] + sign * offset_m
                y = _r(rng.uniform(lo + along_m / 2.0, hi - along_m / 2.0))
            else:
                face = Side.NORTH if sign > 0 else Side.SOUTH
                size = (along_m, depth_m)
                lo, hi = sorted((wall.start[0], wall.end[0]))
                if hi - lo < along_m:
                    continue
                y = wall.start[1] + sign * offset_m
                x = _r(rng.uniform(lo + along_m / 2.0, hi - along_m / 2.0))
        else:
            # Free-standing, any side open to the robot; a shelf faces one of its long sides.
            face = rng.choice(_SIDES)
            nx, _ = _NORMALS[face]
            size = (depth_m, along_m) if nx else (along_m, depth_m)
            x = _r(rng.uniform(size[0] / 2.0, w - size[0] / 2.0))
            y = _r(rng.uniform(size[1] / 2.0, h - size[1] / 2.0))
        item = Furniture(
            name=name,
            type=kind,
            center=(_r(x), _r(y)),
            size_m=size,
            face=face,
            slots=slots,
        )
        if placer.fits(item, against_outer=against_outer, mount=mount) and _observable(
            item, placer
        ):
            return item
    return None


def _observable(item: Furniture, placer: _Placer) -> bool:
    """Whether one scan from a clear pose in front of `item` sees all its marker slots.

    Checked for each piece as it is placed (against what stands already); the final check over
    the finished floor plan (`_viewpoint_offsets_m`) catches occlusion by later pieces.
    """
    probe = Scenario(
        name="probe",
        world=World(
            room=placer.room,
            walls=tuple(placer.walls),
            place_types=PLACE_TYPES,
            places=(item,),
        ),
        robot=placer.robot,
        camera=placer.camera,
        objects=(),
        tasks=(),
    )
    floorplan = FloorPlan.from_scenario(probe)
    camera = CameraModel.from_scenario(placer.camera)
    place = floorplan.place(item.name)
    obstacles = [*placer.shapes, *placer.wall_shapes, _rect(item)]
    room = placer.room_box(placer.robot.radius_m + _CLEAR_M)
    for pose in _front_poses(place, placer.camera):
        point = Point(pose.x_m, pose.y_m)
        clear = room.covers(point) and all(
            point.distance(o) >= placer.robot.radius_m + _CLEAR_M for o in obstacles
        )
        if clear and camera.covers(pose, place, floorplan):
            return True
    return False


def _front_poses(place: Place, camera: Camera) -> list[Pose2D]:
    """Poses on the face normal through the look-at point, from the access pose outwards."""
    cx, cy = place.look_at_xy
    nx, ny = place.normal_xy
    first_m = math.dist(place.access_pose.xy(), (cx, cy))
    poses = []
    for k in range(8):
        d_m = first_m + k * max(0.0, camera.range_m - first_m) / 7.0
        xy = (cx + nx * d_m, cy + ny * d_m)
        poses.append(Pose2D(xy[0], xy[1], heading(xy, (cx, cy))))
    return poses


class _FreeSpace:
    """Where the robot's centre may be, and shortest drives between the start and the access
    poses: a visibility graph over the corners of the inflated obstacles, solved at once by
    Floyd-Warshall. The simulator's planner (`activeobs.world.paths`) works the same way but
    solves every pair of corners, which costs more than all the rest of a layout; the
    generator needs a dozen sources only."""

    def __init__(self, floorplan: FloorPlan, radius_m: float) -> None:
        inflated = [o.polygon.buffer(radius_m, join_style="mitre") for o in floorplan.obstacles]
        room = floorplan.room.buffer(-radius_m, join_style="mitre")
        self.free = room.difference(shapely.union_all(inflated)) if inflated else room
        shapely.prepare(self.free)
        start = Point(floorplan.start_pose.xy())
        self.region = next(
            (part for part in shapely.get_parts(self.free) if part.covers(start)), None
        )
        self.sources = [floorplan.start_pose.xy()]
        self.sources += [p.access_pose.xy() for p in floorplan.places.values()]
        corners = [
            xy
            for o in floorplan.obstacles
            for xy in o.polygon.buffer(radius_m + 1e-3, join_style="mitre").exterior.coords[:-1]
        ]
        points = np.array([*self.sources, *corners], dtype=float).reshape(-1, 2)
        inside = np.asarray(shapely.covers(self.free, shapely.points(points)), dtype=bool)
        inside[: len(self.sources)] = True  # an unreachable source stays, at infinite distance
        points = points[inside]
        n = len(points)
        i, j = np.triu_indices(n, k=1)
        segments = shapely.linestrings(np.stack([points[i], points[j]], axis=1))
        visible = np.asarray(shapely.covers(self.free, segments), dtype=bool)
        dist = np.full((n, n), np.inf)
        np.fill_diagonal(dist, 0.0)
        lengths = np.hypot(*(points[j] - points[i]).T)
        dist[i[visible], j[visible]] = lengths[visible]
        dist[j[visible], i[visible]] = lengths[visible]
        for k in range(n):
            dist = np.minimum(dist, dist[:, k, None] + dist[None, k, :])
        self.distance_m = dist[: len(self.sources), : len(self.sources)]

    def reachable(self, xy: tuple[float, float]) -> bool:
        return self.region is not None and bool(self.region.covers(Point(xy)))


def _viewpoint_offsets_m(
    floorplan: FloorPlan, free: _FreeSpace, camera: Camera
) -> dict[str, float] | None:
    """For each place, how far behind its access pose the nearest reachable pose on its face
    normal stands that covers it whole (0: the access pose itself); None when a place has none.
    """
    model = CameraModel.from_scenario(camera)
    offsets: dict[str, float] = {}
    for name, place in floorplan.places.items():
        poses = _front_poses(place, camera)
        found = next(
            (p for p in poses if free.reachable(p.xy()) and model.covers(p, place, floorplan)),
            None,
        )
        if found is None:
            return None
        offsets[name] = math.dist(found.xy(), place.access_pose.xy())
    return offsets


@dataclass(frozen=True)
class _Durations:
    """The nominal durations drawn for a layout, before they become the behaviors'."""

    scan_s: float
    fetch_s: float
    fetch_failed_s: float
    place_s: float
    jitter_fraction: float


@dataclass(frozen=True)
class _Legs:
    """The longest drive to a shelf and to a table from any place or the start, in seconds."""

    to_shelf_s: float
    to_table_s: float
    # The longest a verify at a place needs to move from the access pose to a pose covering the
    # place: turn away, drive, turn back (0 when every access pose covers its place).
    reposition_s: float


def _legs(
    floorplan: FloorPlan, free: _FreeSpace, robot: Robot, offsets_m: dict[str, float]
) -> _Legs | None:
    """None when some place cannot be reached. Turning is bounded by half a turn at each end,
    plus half a turn for the corners on the way."""
    if not np.isfinite(free.distance_m).all():
        return None
    turn_s = 1.5 * math.pi / robot.angular_speed_radps
    longest = {SHELF: 0.0, TABLE: 0.0}
    for index, place in enumerate(floorplan.places.values()):
        # Column index + 1: source 0 is the start pose.
        drive_m = float(free.distance_m[:, index + 1].max())
        travel_s = drive_m / robot.linear_speed_mps + turn_s
        longest[place.type] = max(longest[place.type], travel_s)
    back_m = max(offsets_m.values())
    reposition_s = 0.0
    if back_m > 0.0:
        reposition_s = 2.0 * math.pi / robot.angular_speed_radps + back_m / robot.linear_speed_mps
    return _Legs(longest[SHELF], longest[TABLE], reposition_s)


def _populate(
    rng: random.Random, profile: WorldProfile, layout: _Layout, seed: int
) -> Scenario | None:
    world = World(
        room=layout.room, walls=layout.walls, place_types=PLACE_TYPES, places=layout.furniture
    )
    skeleton = Scenario(
        name="skeleton",
        world=world,
        robot=layout.robot,
        camera=layout.camera,
        objects=(),
        tasks=(),
    )
    floorplan = FloorPlan.from_scenario(skeleton)
    free = _FreeSpace(floorplan, layout.robot.radius_m)
    offsets_m = _viewpoint_offsets_m(floorplan, free, layout.camera)
    if offsets_m is None:
        return None
    legs = _legs(floorplan, free, layout.robot, offsets_m)
    if legs is None:
        return None
    shelves = [f for f in layout.furniture if f.type == SHELF]
    tables = [f for f in layout.furniture if f.type == TABLE]
    books, tasks, events = _books_and_tasks(rng, profile, shelves, tables)
    durations = _Durations(
        scan_s=_uniform(rng, (4.0, 10.0), 0.5),
        fetch_s=_uniform(rng, (15.0, 30.0), 0.5),
        fetch_failed_s=_uniform(rng, (10.0, 15.0), 0.5),
        place_s=_uniform(rng, (8.0, 15.0), 0.5),
        jitter_fraction=0.0 if _chance(rng, 0.3) else _uniform(rng, (0.01, 0.15)),
    )
    scheduling = Scheduling(
        safety_margin_s=_uniform(rng, (2.0, 8.0), 0.5),
        max_detour_s=_uniform(rng, (0.0, 60.0), 1.0),
    )
    limits = _limits(rng, profile, durations, legs, n_shelves=len(shelves))
    knowledge = _knowledge(rng, profile, books, shelves)
    movers = _movers(rng, profile, events, shelves)
    search_order: tuple[str, ...] = ()
    if _chance(rng, 0.4):
        search_order = tuple(rng.sample([s.name for s in shelves], len(shelves)))
    faults = Faults()
    if _chance(rng, profile.fault_share):
        faults = Faults(
            navigation_abort=_up_to(rng, profile.max_fault, zero_share=0.4),
            grasp_failure=_up_to(rng, profile.max_fault, zero_share=0.4),
            place_failure=_up_to(rng, profile.max_fault, zero_share=0.4),
        )
    description = (
        f"random library (activeobs.experiments.random_worlds, profile {profile.name}, seed "
        f"{seed}): {layout.room.width_m:g} x {layout.room.height_m:g} m, "
        f"{len(layout.walls)} wall segments, {len(shelves)} shelves, {len(tables)} tables, "
        f"{len(books)} books, {len(tasks)} tasks"
    )
    return Scenario(
        name=f"random_{profile.name}_{seed}",
        description=description,
        seed=seed,
        world=world,
        robot=layout.robot,
        camera=layout.camera,
        domain="library",
        durations_s={
            "fetch": durations.fetch_s,
            "place": durations.place_s,
            "search": durations.scan_s,
            "verify": durations.scan_s,
        },
        limits_s=limits,
        simulation=Simulation(
            jitter_fraction=durations.jitter_fraction,
            absent_attempt_s=durations.fetch_failed_s,
        ),
        faults=faults,
        objects=books,
        knowledge=knowledge,
        movers=movers,
        tasks=tasks,
        search_order=search_order,
        scheduling=scheduling,
    )


def _books_and_tasks(
    rng: random.Random,
    profile: WorldProfile,
    shelves: Sequence[Furniture],
    tables: Sequence[Furniture],
) -> tuple[tuple[WorldObject, ...], tuple[str, ...], list[MoverEvent]]:
    """Books at t = 0, their tasks, and the readers' scripted moves (at t = 0 and later).

    Capacity is respected throughout: at t = 0 no place holds more books than its slots, and
    no table is asked to receive more books than it has slots left after everything that lies
    there or that readers bring there. Readers move books onto shelves only.
    """
    free = {f.name: _capacity(f) for f in (*shelves, *tables)}
    shelf_room = sum(_capacity(f) for f in shelves)
    low, high = profile.books
    # Keep a free slot on the shelves so that readers can move books.
    n_books = rng.randint(min(low, shelf_room - 1), max(1, min(high, shelf_room - 1)))
    n_distractors = rng.randint(0, min(profile.max_distractors, n_books - 1))
    table_room = sum(_capacity(f) for f in tables)
    n_tasks = min(n_books - n_distractors, table_room)
    marker_ids = rng.sample(range(1, 250), n_books)
    places: dict[str, str] = {}
    tasks: list[str] = []
    for index in range(n_books):
        name = f"book_{index + 1}"
        if index < n_tasks:
            table = rng.choice([t.name for t in tables if free[t.name] > 0])
            free[table] -= 1
            tasks.append(f"on({name}, {table})")
            options = [s.name for s in shelves if free[s.name] > 0]
        else:
            options = [f.name for f in (*shelves, *tables) if free[f.name] > 0]
            if tables and _chance(rng, 0.7):
                options = [o for o in options if o.startswith("shelf")] or options
        place = rng.choice(options)
        free[place] -= 1
        places[name] = place
    books = tuple(
        WorldObject(name=name, type="book", marker_id=marker_ids[i], at=place)
        for i, (name, place) in enumerate(places.items())
    )
    rng.shuffle(tasks)
    # Readers: some books moved before the run, a few moves during it.
    events: list[MoverEvent] = []
    where = dict(places)
    shelf_names = [s.name for s in shelves]
    move_share = rng.uniform(0.0, 0.6)
    scripted: list[tuple[float, str]] = [(0.0, b) for b in places if _chance(rng, move_share)]
    for _ in range(rng.randint(0, profile.max_scripted_moves)):
        t_s = _uniform(rng, (5.0, profile.last_scripted_move_s), 0.1)
        scripted.append((t_s, rng.choice(list(places))))
    for t_s, book in sorted(scripted):
        destinations = [s for s in shelf_names if s != where[book] and free[s] > 0]
        if not destinations:
            continue
        to_place = rng.choice(destinations)
        events.append(MoverEvent(t_s=t_s, object=book, from_place=where[book], to_place=to_place))
        free[where[book]] += 1
        free[to_place] -= 1
        where[book] = to_place
    return books, tuple(tasks), events


def _limits(
    rng: random.Random,
    profile: WorldProfile,
    durations: _Durations,
    legs: _Legs,
    *,
    n_shelves: int,
) -> dict[str, float | None]:
    """Tight limits leave little slack above the longest drive or nominal duration; loose ones
    two to four times that, or none. Never below what the behavior needs unhindered."""
    slow = 1.0 + durations.jitter_fraction

    def limit(need_s: float, tight: bool) -> float | None:
        if tight:
            return _ceil(need_s * rng.uniform(1.05, 1.3))
        if _chance(rng, 0.2):
            return None
        return _ceil(need_s * rng.uniform(2.0, 4.0))

    tight = _chance(rng, profile.tight_limits_share)
    tour_s = n_shelves * (legs.to_shelf_s + durations.scan_s)
    limits = {
        "goto_shelf": limit(legs.to_shelf_s + 1.0, tight),
        "goto_table": limit(legs.to_table_s + 1.0, tight),
        "fetch": limit(durations.fetch_s * slow, tight),
        "place": limit(durations.place_s * slow, tight),
        # A verify drives to a viewpoint near the place first: a few seconds on top of the
        # scan, or what moving off the access pose to a covering pose takes, if more.
        "verify": limit(durations.scan_s * slow + max(6.0, legs.reposition_s), tight),
    }
    limits["search"] = None if _chance(rng, 0.7) else _ceil(tour_s * rng.uniform(1.0, 2.0))
    return limits


def _ceil(value_s: float, step_s: float = 0.5) -> float:
    return round(math.ceil(value_s / step_s) * step_s, 6)


def _knowledge(
    rng: random.Random,
    profile: WorldProfile,
    books: Sequence[WorldObject],
    shelves: Sequence[Furniture],
) -> Knowledge:
    half_life_s = _uniform(rng, (300.0, 1800.0), 10.0)
    threshold = _uniform(rng, (0.4, 0.8), 0.05)
    prior: list[PriorFact] = []
    if not _chance(rng, profile.no_prior_share):
        known_share = 1.0 if _chance(rng, 0.4) else rng.uniform(0.2, 0.9)
        for book in books:
            if not _chance(rng, known_share):
                continue
            place = book.at
            if _chance(rng, 0.15):  # wrong on purpose, whatever the readers do
                others = [s.name for s in shelves if s.name != book.at]
                place = rng.choice(others) if others else place
            age_s = rng.choice((0.0, _uniform(rng, (0.0, 600.0), 1.0)))
            if _chance(rng, 0.4):
                age_s = _uniform(rng, (600.0, 3600.0), 1.0)
            prior.append(
                PriorFact(
                    fact=f"on({book.name}, {place})",
                    confidence=_uniform(rng, (0.3, 1.0)),
                    age_s=age_s,
                )
            )
    per_predicate = {"on": half_life_s} if _chance(rng, 0.5) else {}
    return Knowledge(
        threshold=threshold,
        default_half_life_s=half_life_s,
        half_life_s=per_predicate,
        prior=tuple(prior),
    )


def _movers(
    rng: random.Random,
    profile: WorldProfile,
    events: Sequence[MoverEvent],
    shelves: Sequence[Furniture],
) -> Movers:
    stochastic = StochasticMovers()
    if _chance(rng, profile.stochastic_share):
        names = [s.name for s in shelves]
        places: tuple[str, ...] = ()
        if len(names) > 2 and _chance(rng, 0.4):
            places = tuple(sorted(rng.sample(names, rng.randint(2, len(names) - 1))))
        until_s = None if _chance(rng, 0.5) else _uniform(rng, (300.0, 1800.0), 10.0)
        stochastic = StochasticMovers(
            rate_per_s=_r(rng.uniform(1.0 / 900.0, 1.0 / 120.0), 0.0001),
            places=places,
            until_s=until_s,
        )
    return Movers(
        events=tuple(events),
        stochastic=stochastic,
        spare_delivered=_chance(rng, 0.5),
    )
