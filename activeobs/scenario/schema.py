"""The scenario schema. Every model forbids unknown keys so that a typo is an error.

Structural checks (types, ranges) live on the fields; checks across fields (unknown place names,
overlapping furniture, a start pose inside a shelf...) live in `activeobs.scenario.checks`.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

SCHEMA_VERSION = 1

NonNegative = Annotated[float, Field(ge=0.0)]
Positive = Annotated[float, Field(gt=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
Name = Annotated[str, Field(min_length=1, pattern=NAME_PATTERN)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Side(StrEnum):
    """Compass direction a furniture's accessible side faces."""

    NORTH = "north"
    SOUTH = "south"
    EAST = "east"
    WEST = "west"


class FurnitureKind(StrEnum):
    SHELF = "shelf"
    TABLE = "table"


class Room(_Model):
    width_m: Positive
    height_m: Positive
    door_x_m: float | None = Field(None, description="centre of the door on the south wall")
    door_width_m: Positive = 1.2


class Wall(_Model):
    """An interior wall segment with a thickness."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness_m: Positive = 0.1


class Furniture(_Model):
    """An axis-aligned rectangle. Books sit on its accessible side (`face`)."""

    name: Name
    kind: FurnitureKind
    center: tuple[float, float]
    size_m: tuple[Positive, Positive] = Field(description="extent along x and along y")
    face: Side
    # Strict: pydantic would otherwise read the strings 'yes', 'on', 'off'... as booleans.
    occludes: Annotated[bool, Strict()] | None = Field(
        None, description="blocks the camera; default: shelves yes, tables no"
    )
    slots: Annotated[int, Strict(), Field(ge=1, le=64)] | None = Field(
        None, description="how many objects fit on it; default: shelves 5, tables 3"
    )

    @property
    def capacity(self) -> int:
        if self.slots is not None:
            return self.slots
        return DEFAULT_SLOTS[self.kind]

    @property
    def blocks_view(self) -> bool:
        if self.occludes is not None:
            return self.occludes
        return self.kind is FurnitureKind.SHELF


DEFAULT_SLOTS = {FurnitureKind.SHELF: 5, FurnitureKind.TABLE: 3}


class World(_Model):
    room: Room
    walls: tuple[Wall, ...] = ()
    furniture: tuple[Furniture, ...]


class StartPose(_Model):
    x_m: float
    y_m: float
    yaw_deg: float = 0.0


class Robot(_Model):
    radius_m: Positive = 0.3
    linear_speed_mps: Positive = 0.3
    angular_speed_radps: Positive = 0.8
    standoff_m: NonNegative = Field(
        0.4, description="gap between the robot's edge and the furniture at an access pose"
    )
    start: StartPose


class Camera(_Model):
    fov_deg: Annotated[float, Field(gt=0.0, le=360.0)] = 60.0
    range_m: Positive = 3.0
    max_view_angle_deg: Annotated[float, Field(gt=0.0, le=90.0)] = 60.0
    miss_probability: Probability = 0.0
    false_positive_rate: Probability = Field(
        0.0, description="probability, per scan and per covered place, of one spurious marker"
    )


class Durations(_Model):
    """Nominal durations of the non-motion skills, in seconds."""

    scan_s: NonNegative = 8.0
    fetch_s: NonNegative = 25.0
    fetch_failed_s: NonNegative = 20.0
    place_s: NonNegative = 12.0
    jitter_fraction: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        0.0, description="each duration is scaled by a seeded uniform draw in [1-j, 1+j]"
    )


class Faults(_Model):
    """Skill faults the simulator injects, each a probability per attempt, from a seeded stream."""

    navigation_abort: Probability = Field(
        0.0, description="a navigation stops short of its goal and fails"
    )
    grasp_failure: Probability = Field(0.0, description="a fetch fails with the book in reach")
    place_failure: Probability = Field(0.0, description="a place fails; the robot keeps the book")


class Limits(_Model):
    """Maximum execution time per behavior kind; null means unbounded."""

    goto_shelf_s: NonNegative | None = 70.0
    goto_table_s: NonNegative | None = 70.0
    fetch_s: NonNegative | None = 60.0
    place_s: NonNegative | None = 30.0
    verify_s: NonNegative | None = 15.0
    search_s: NonNegative | None = None


class Book(_Model):
    name: Name
    marker_id: Annotated[int, Field(ge=0)]
    place: Name = Field(description="true place at t = 0")


class PriorFact(_Model):
    book: Name
    place: Name
    confidence: Probability = 1.0
    age_s: NonNegative = 0.0


class Knowledge(_Model):
    threshold: Probability = 0.6
    default_half_life_s: Positive = 600.0
    half_life_s: dict[str, Positive] = Field(
        default_factory=dict, description="per predicate, for example {on: 600}"
    )
    prior: tuple[PriorFact, ...] = ()


class ReaderEvent(_Model):
    t_s: NonNegative
    book: Name
    from_place: Name = Field(alias="from")
    to_place: Name = Field(alias="to")

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class StochasticReaders(_Model):
    rate_per_s: NonNegative = 0.0
    places: tuple[Name, ...] = Field(
        (), description="places readers put books on; empty means every shelf"
    )
    until_s: Positive | None = None


class Readers(_Model):
    events: tuple[ReaderEvent, ...] = ()
    stochastic: StochasticReaders = StochasticReaders()
    # Strict: a quoted "no" must not read as False.
    spare_delivered: Annotated[bool, Strict()] = Field(
        True, description="readers leave books the robot has delivered where they are"
    )


class Task(_Model):
    book: Name
    to: Name


class Scheduling(_Model):
    safety_margin_s: NonNegative = 5.0
    max_detour_s: NonNegative = Field(
        30.0, description="an opportunistic observation may cost at most this much extra time"
    )
    tick_s: Positive = Field(0.5, description="virtual time between feedback messages")
    stall_after_s: Annotated[float, Field(gt=0.0, le=86400.0)] = Field(
        120.0, description="a run whose robot idles this long, unfinished, is stalled"
    )
    admission: Literal["paper", "deadline-safe"] = Field(
        "deadline-safe",
        description="Algorithm 4 as in the paper, or with the way back and a margin",
    )


class Scenario(_Model):
    schema_version: int = SCHEMA_VERSION
    name: Name
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    world: World
    robot: Robot
    camera: Camera = Camera()
    durations: Durations = Durations()
    faults: Faults = Faults()
    limits: Limits = Limits()
    books: tuple[Book, ...]
    knowledge: Knowledge = Knowledge()
    readers: Readers = Readers()
    tasks: tuple[Task, ...]
    search_order: tuple[Name, ...] = Field(
        (), description="places an exhaustive search visits first; then every other place"
    )
    scheduling: Scheduling = Scheduling()

    def furniture_named(self, name: str) -> Furniture:
        for item in self.world.furniture:
            if item.name == name:
                return item
        raise KeyError(name)

    def shelves(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.world.furniture if f.kind is FurnitureKind.SHELF)

    def tables(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.world.furniture if f.kind is FurnitureKind.TABLE)

    def effective_search_order(self) -> tuple[str, ...]:
        """Where a search looks first, in order: `search_order`, or every shelf."""
        return self.search_order or self.shelves()

    def search_fallback(self) -> tuple[str, ...]:
        """Every other place a book can lie on: searched once the first places are covered."""
        first = set(self.effective_search_order())
        return tuple(p for p in (*self.shelves(), *self.tables()) if p not in first)
