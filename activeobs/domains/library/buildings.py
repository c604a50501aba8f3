"""Seeded grid-like buildings of any size, for benchmarks and scale tests.

`grid_building(n_places, seed=...)` lays out a grid of 12 m x 9 m rooms separated by interior
walls, each wall with a door (or, now and then, no wall at all: an open plan). A room holds up to
14 places: four shelves along its north wall, an island of eight back-to-back shelves in the
middle and two tables in the south. Rooms fill in order until `n_places` places exist; the
robot starts in the first room. Each room is a region: a search looks through the room where
the book was last believed first. The same arguments always give the same scenario, and every
scenario passes `activeobs.scenario.checks.check_scenario` (access poses clear and reachable).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

from activeobs.domains.library.synthetic import PLACE_TYPES
from activeobs.scenario.schema import (
    Knowledge,
    Place,
    PriorFact,
    Robot,
    Room,
    Scenario,
    Side,
    StartPose,
    Wall,
    World,
    WorldObject,
)

SHELF, TABLE = "shelf", "table"

ROOM_W_M = 12.0
ROOM_H_M = 9.0
WALL_THICKNESS_M = 0.2
DOOR_WIDTH_M = 1.6
OPEN_EDGE_PROBABILITY = 0.2
PLACES_PER_ROOM = 14

_SHELF_SIZE_M = (1.2, 0.4)
_TABLE_SIZE_M = (1.2, 0.8)
# Door centres along a wall, in room coordinates: clear of the shelves along the north wall.
_DOOR_X_RANGE_M = (5.0, 7.0)
_DOOR_Y_RANGE_M = (1.2, 7.4)
_ISLAND_SHIFT_M = 0.6
_STALE_AGE_S = 900.0
_MOVE_NEAREST = 12  # a room holds 12 shelves


def _room_template(shift_m: float) -> list[tuple[str, float, float, Side]]:
    """(kind, x, y, face) in room coordinates, in fill order: tables early so that small
    buildings have delivery destinations."""
    north_y = ROOM_H_M - WALL_THICKNESS_M / 2.0 - _SHELF_SIZE_M[1] / 2.0 - 0.05
    island_xs = [4.2 + shift_m + 1.2 * k for k in range(4)]
    return [
        (TABLE, 2.5, 1.5, Side.NORTH),
        (SHELF, 1.5, north_y, Side.SOUTH),
        (SHELF, 3.5, north_y, Side.SOUTH),
        (TABLE, 9.5, 1.5, Side.NORTH),
        (SHELF, 8.5, north_y, Side.SOUTH),
        (SHELF, 10.5, north_y, Side.SOUTH),
        *((SHELF, x, 4.3, Side.SOUTH) for x in island_xs),
        *((SHELF, x, 4.7, Side.NORTH) for x in island_xs),
    ]


def _move(
    books: tuple[WorldObject, ...],
    prior: tuple[PriorFact, ...],
    count: int,
    centres: dict[str, tuple[float, float]],
    shelves: list[str],
    with_room: Callable[[list[str]], str],
    room_on: dict[str, int],
) -> tuple[tuple[WorldObject, ...], tuple[PriorFact, ...]]:
    """The first `count` books put on another shelf nearby (one of the `_MOVE_NEAREST` shelves
    nearest to theirs: a reader puts a book down in the same room, or the next); their prior
    made 900 s old (stale at the default half-life and threshold: 0.9 * 2^(-900/600) = 0.32 <
    0.6)."""
    moved_books = list(books)
    moved_prior = list(prior)
    for k in range(count):
        old = books[k].at
        ox, oy = centres[old]
        free = [s for s in shelves if s != old and room_on[s] > 0]
        free.sort(key=lambda s: math.hypot(centres[s][0] - ox, centres[s][1] - oy))
        moved_books[k] = books[k].model_copy(update={"at": with_room(free[:_MOVE_NEAREST])})
        room_on[old] += 1
        moved_prior[k] = prior[k].model_copy(update={"age_s": _STALE_AGE_S})
    return tuple(moved_books), tuple(moved_prior)


def _round(value: float) -> float:
    # Coordinates on a 5 cm grid keep the generated files readable.
    return round(value * 20.0) / 20.0


def _wall_with_door(
    start: tuple[float, float], end: tuple[float, float], door_at_m: float
) -> list[Wall]:
    """A straight wall from `start` to `end` with a door centred `door_at_m` along it."""
    length_m = math.dist(start, end)
    ux, uy = (end[0] - start[0]) / length_m, (end[1] - start[1]) / length_m
    lo_m, hi_m = door_at_m - DOOR_WIDTH_M / 2.0, door_at_m + DOOR_WIDTH_M / 2.0
    lo = (start[0] + ux * lo_m, start[1] + uy * lo_m)
    hi = (start[0] + ux * hi_m, start[1] + uy * hi_m)
    return [
        Wall(start=start, end=lo, thickness_m=WALL_THICKNESS_M),
        Wall(start=hi, end=end, thickness_m=WALL_THICKNESS_M),
    ]


def grid_building(
    n_places: int, *, seed: int, n_books: int | None = None, n_tasks: int = 3, moved: int = 0
) -> Scenario:
    """A building with exactly `n_places` places (shelves and tables).

    `n_books` books (default: one per shelf) sit on random shelves, each with a prior fact;
    the first `n_tasks` of them are to be delivered to random tables. No place gets more books
    than it has slots. The first `moved` of the delivered books were moved by readers to another
    shelf 15 minutes ago: the prior still names the old shelf, and is stale.
    """
    if n_places < 2:
        raise ValueError(f"n_places must be at least 2 (a shelf and a table), got {n_places}")
    rng = random.Random(seed)
    n_rooms = math.ceil(n_places / PLACES_PER_ROOM)
    cols = math.ceil(math.sqrt(n_rooms))
    rows = math.ceil(n_rooms / cols)
    width_m, height_m = cols * ROOM_W_M, rows * ROOM_H_M

    walls: list[Wall] = []
    for row in range(rows):
        for col in range(cols):
            x0, y0 = col * ROOM_W_M, row * ROOM_H_M
            # The west wall of each room but the first column, then its south wall.
            if col > 0 and rng.random() >= OPEN_EDGE_PROBABILITY:
                door = _round(rng.uniform(*_DOOR_Y_RANGE_M))
                walls += _wall_with_door((x0, y0), (x0, y0 + ROOM_H_M), door)
            if row > 0 and rng.random() >= OPEN_EDGE_PROBABILITY:
                door = _round(rng.uniform(*_DOOR_X_RANGE_M))
                walls += _wall_with_door((x0, y0), (x0 + ROOM_W_M, y0), door)

    furniture: list[Place] = []
    counts = {SHELF: 0, TABLE: 0}
    for room in range(n_rooms):
        x0, y0 = (room % cols) * ROOM_W_M, (room // cols) * ROOM_H_M
        shift_m = _round(rng.uniform(-_ISLAND_SHIFT_M, _ISLAND_SHIFT_M))
        for kind, x, y, face in _room_template(shift_m):
            if len(furniture) == n_places:
                break
            counts[kind] += 1
            furniture.append(
                Place(
                    name=f"{kind}_{counts[kind]}",
                    type=kind,
                    center=(x0 + x, y0 + y),
                    size_m=_SHELF_SIZE_M if kind == SHELF else _TABLE_SIZE_M,
                    face=face,
                    region=f"room_{room + 1}",
                )
            )

    room_on = {f.name: PLACE_TYPES[f.type].slots for f in furniture}
    shelves = [f.name for f in furniture if f.type == SHELF]
    tables = [f.name for f in furniture if f.type == TABLE]
    count = len(shelves) if n_books is None else n_books
    n_tasks = min(n_tasks, count)
    if count > sum(room_on[s] for s in shelves) or n_tasks > sum(room_on[t] for t in tables):
        raise ValueError(f"{count} books or {n_tasks} deliveries do not fit in {n_places} places")
    if moved > 0 and count == sum(room_on[s] for s in shelves):
        raise ValueError(f"no free shelf slot to move a book to among {n_places} places")

    def with_room(names: list[str]) -> str:
        """A random place of `names` with a free slot, which it then takes."""
        name = rng.choice([n for n in names if room_on[n] > 0])
        room_on[name] -= 1
        return name

    books = tuple(
        WorldObject(name=f"book_{k + 1}", type="book", marker_id=k + 1, at=with_room(shelves))
        for k in range(count)
    )
    tasks = tuple(f"on({b.name}, {with_room(tables)})" for b in books[:n_tasks])
    prior = tuple(PriorFact(fact=f"on({b.name}, {b.at})", confidence=0.9) for b in books)
    if moved > 0:
        centres = {f.name: f.center for f in furniture}
        books, prior = _move(
            books, prior, min(moved, n_tasks), centres, shelves, with_room, room_on
        )
    return Scenario(
        name=f"grid_{n_places}_places_seed_{seed}",
        description="generated by activeobs.domains.library.buildings.grid_building",
        seed=seed,
        domain="library",
        world=World(
            room=Room(width_m=width_m, height_m=height_m, door_x_m=ROOM_W_M / 2.0),
            walls=tuple(walls),
            place_types=PLACE_TYPES,
            places=tuple(furniture),
        ),
        robot=Robot(start=StartPose(x_m=ROOM_W_M / 2.0, y_m=2.5, yaw_deg=90.0)),
        objects=books,
        knowledge=Knowledge(prior=prior),
        tasks=tasks,
    )
