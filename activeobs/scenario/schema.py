"""The scenario schema (version 2). Every model forbids unknown keys so that a typo is an error.

A scenario is a world of places, objects the robot may carry or look for (books, parcels,
medicine), people who move on their own (patients), the robot and its camera, what the robot
believes at the start, the tasks, and how the run is scheduled. Which objects and places exist,
and what facts mean, comes from the scenario's domain (`domain:`): the facts in `knowledge.prior`
and `tasks` are facts of that domain, such as on(book_1, table_4) or at(patient_4, room_2).

Structural checks (types, ranges) live on the fields; checks across fields and against the
domain (unknown names, types, predicates, overlapping places...) in `activeobs.scenario.checks`.
Numbers are strict: a quoted "1.5" or a boolean is not a number, and NaN and infinities are
refused everywhere.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

SCHEMA_VERSION = 2

Number = Annotated[float, Strict()]
NonNegative = Annotated[float, Strict(), Field(ge=0.0)]
Positive = Annotated[float, Strict(), Field(gt=0.0)]
Probability = Annotated[float, Strict(), Field(ge=0.0, le=1.0)]
Count = Annotated[int, Strict(), Field(ge=0)]
Flag = Annotated[bool, Strict()]  # pydantic would otherwise read "yes", "on", "off"... as booleans
NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_-]*$"
Name = Annotated[str, Field(min_length=1, max_length=64, pattern=NAME_PATTERN)]
FACT_PATTERN = r"^\s*[A-Za-z][\w-]*\s*\(\s*([^(),\s]+\s*(,\s*[^(),\s]+\s*)*)?\)\s*$"
# No min_length: the pattern needs "p()" already, and its message names a fact.
FactText = Annotated[str, Field(max_length=256, pattern=FACT_PATTERN, description="pred(arg, ...)")]
Coordinate = Annotated[float, Strict(), Field(ge=-1e4, le=1e4)]
Metres = Annotated[float, Strict(), Field(gt=0.0, le=1e4)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Side(StrEnum):
    """Compass direction a place's accessible side faces."""

    NORTH = "north"
    SOUTH = "south"
    EAST = "east"
    WEST = "west"


class Surface(StrEnum):
    """Where objects lie on a place: along its accessible face (a shelf, a rack) or on its
    top (a table, a dock, a bed), which decides where the camera must look."""

    FACE = "face"
    TOP = "top"


class Room(_Model):
    width_m: Metres
    height_m: Metres
    door_x_m: Coordinate | None = Field(None, description="centre of the door on the south wall")
    door_width_m: Metres = 1.2


class Wall(_Model):
    """An interior wall segment with a thickness."""

    start: tuple[Coordinate, Coordinate]
    end: tuple[Coordinate, Coordinate]
    thickness_m: Metres = 0.1


class PlaceType(_Model):
    """What every place of one type is like, unless the place says otherwise."""

    slots: Annotated[int, Strict(), Field(ge=1, le=64)] = 3
    occludes: Flag = False
    surface: Surface = Surface.TOP


class Place(_Model):
    """An axis-aligned rectangle where objects lie, such as a shelf, a table or a rack.

    `type` is one of the domain's place types. `region` groups places for search: a ward of
    rooms, an aisle of racks; searches look through the region where an object was last known
    first.
    """

    name: Name
    type: Name
    center: tuple[Coordinate, Coordinate]
    size_m: tuple[Metres, Metres] = Field(description="extent along x and along y")
    face: Side
    slots: Annotated[int, Strict(), Field(ge=1, le=64)] | None = None
    occludes: Flag | None = Field(None, description="blocks the camera (default: the type's)")
    surface: Surface | None = None
    region: Name | None = None


class World(_Model):
    room: Room
    walls: tuple[Wall, ...] = Field((), max_length=2000)
    place_types: dict[Name, PlaceType] = Field(default_factory=dict)
    places: tuple[Place, ...] = Field(max_length=5000)

    def place_type(self, place: Place) -> PlaceType:
        return self.place_types.get(place.type, PlaceType())

    def slots_of(self, place: Place) -> int:
        return place.slots if place.slots is not None else self.place_type(place).slots

    def occludes(self, place: Place) -> bool:
        return place.occludes if place.occludes is not None else self.place_type(place).occludes

    def surface_of(self, place: Place) -> Surface:
        return place.surface if place.surface is not None else self.place_type(place).surface

    def place_named(self, name: str) -> Place:
        for place in self.places:
            if place.name == name:
                return place
        raise KeyError(name)


class StartPose(_Model):
    x_m: Coordinate
    y_m: Coordinate
    yaw_deg: Annotated[float, Strict(), Field(ge=-720.0, le=720.0)] = 0.0


class Robot(_Model):
    radius_m: Annotated[float, Strict(), Field(ge=0.05, le=5.0)] = 0.3
    linear_speed_mps: Annotated[float, Strict(), Field(ge=0.01, le=10.0)] = 0.3
    angular_speed_radps: Annotated[float, Strict(), Field(ge=0.01, le=20.0)] = 0.8
    standoff_m: Annotated[float, Strict(), Field(ge=0.0, le=5.0)] = Field(
        0.4, description="gap between the robot's edge and the place at an access pose"
    )
    carry_capacity: Annotated[int, Strict(), Field(ge=1, le=1000)] = Field(
        1, description="objects the robot carries at once: 1 for a gripper, more for a cart"
    )
    start: StartPose


class Camera(_Model):
    fov_deg: Annotated[float, Strict(), Field(gt=0.0, le=360.0)] = 60.0
    range_m: Annotated[float, Strict(), Field(ge=0.1, le=100.0)] = 3.0
    max_view_angle_deg: Annotated[float, Strict(), Field(gt=0.0, le=90.0)] = 60.0
    miss_probability: Probability = 0.0
    false_positive_rate: Probability = Field(
        0.0, description="probability, per scan and per covered place, of one spurious marker"
    )


class Simulation(_Model):
    """How the simulator plays the world, beyond the durations of the domain's behaviors."""

    jitter_fraction: Annotated[float, Strict(), Field(ge=0.0, lt=1.0)] = Field(
        0.0, description="each duration is scaled by a seeded uniform draw in [1-j, 1+j]"
    )
    absent_attempt_s: Annotated[float, Strict(), Field(ge=0.0, le=3600.0)] = Field(
        20.0, description="how long picking an object that is not there takes to fail"
    )


class Faults(_Model):
    """Skill faults the simulator injects, each a probability per attempt, from a seeded stream."""

    navigation_abort: Probability = Field(
        0.0, description="a navigation stops short of its goal and fails"
    )
    grasp_failure: Probability = Field(0.0, description="a pick fails with the object in reach")
    place_failure: Probability = Field(0.0, description="a place fails; the robot keeps it")


class WorldObject(_Model):
    """Something the robot can see by its marker: an object it carries, or a person."""

    name: Name
    type: Name
    marker_id: Annotated[int, Strict(), Field(ge=0, le=10**9)]
    at: Name = Field(description="the place it is at, t = 0")


class PriorFact(_Model):
    fact: FactText
    confidence: Probability = 1.0
    age_s: Annotated[float, Strict(), Field(ge=0.0, le=1e9)] = 0.0


class Knowledge(_Model):
    threshold: Probability = 0.6
    default_half_life_s: Annotated[float, Strict(), Field(gt=0.0, le=1e9)] = 600.0
    half_life_s: dict[Name, Annotated[float, Strict(), Field(gt=0.0, le=1e9)]] = Field(
        default_factory=dict, description="per observable predicate of the domain: {on: 600}"
    )
    prior: tuple[PriorFact, ...] = Field((), max_length=20000)


class MoverEvent(_Model):
    """Someone moves an object (a reader a book, a worker a parcel) or a person walks."""

    t_s: Annotated[float, Strict(), Field(ge=0.0, le=1e7)]
    object: Name
    from_place: Name = Field(alias="from")
    to_place: Name = Field(alias="to")

    model_config = ConfigDict(
        extra="forbid", frozen=True, populate_by_name=True, allow_inf_nan=False
    )


class StochasticMovers(_Model):
    rate_per_s: Annotated[float, Strict(), Field(ge=0.0, le=10.0)] = 0.0
    objects: tuple[Name, ...] = Field((), description="who or what moves; empty: every object")
    places: tuple[Name, ...] = Field(
        (), description="where they go; empty: any place that can hold them"
    )
    until_s: Annotated[float, Strict(), Field(gt=0.0, le=1e7)] | None = None


class Movers(_Model):
    events: tuple[MoverEvent, ...] = Field((), max_length=20000)
    stochastic: StochasticMovers = StochasticMovers()
    spare_delivered: Flag = Field(
        True, description="movers leave an object the robot has delivered where it is"
    )


class Scheduling(_Model):
    safety_margin_s: Annotated[float, Strict(), Field(ge=0.0, le=3600.0)] = 5.0
    max_detour_s: Annotated[float, Strict(), Field(ge=0.0, le=3600.0)] = Field(
        30.0, description="an opportunistic observation may cost at most this much extra time"
    )
    tick_s: Annotated[float, Strict(), Field(ge=0.01, le=60.0)] = Field(
        0.5, description="virtual time between feedback messages"
    )
    stall_after_s: Annotated[float, Strict(), Field(gt=0.0, le=86400.0)] = Field(
        120.0, description="a run whose robot idles this long, unfinished, is stalled"
    )
    admission: Literal["paper", "deadline-safe"] = Field(
        "deadline-safe",
        description="Algorithm 4 as in the paper, or with the way back and a margin",
    )


class Scenario(_Model):
    schema_version: Annotated[int, Strict()] = SCHEMA_VERSION
    name: Name
    description: str = Field("", max_length=10000)
    seed: Annotated[int, Strict(), Field(ge=0, le=2**32 - 1)] = 0
    domain: str = Field(
        "library", min_length=1, max_length=4096, description="a registered domain or a folder"
    )
    simulator: Name = "world"
    planner: Name = Field(
        "fast-downward",
        description="the task planner: fast-downward, pyperplan, or ortools-routing (deliveries "
        "with capacity 1, for domains that declare `routing`; Fast Downward for the rest)",
    )
    world: World
    robot: Robot
    camera: Camera = Camera()
    durations_s: dict[Name, Annotated[float, Strict(), Field(ge=0.0, le=3600.0)]] = Field(
        default_factory=dict, description="per behavior of the domain: its nominal duration"
    )
    limits_s: dict[Name, Annotated[float, Strict(), Field(ge=0.0, le=86400.0)] | None] = Field(
        default_factory=dict, description="per behavior of the domain: its maximum time"
    )
    simulation: Simulation = Simulation()
    faults: Faults = Faults()
    objects: tuple[WorldObject, ...] = Field(max_length=20000)
    knowledge: Knowledge = Knowledge()
    movers: Movers = Movers()
    tasks: tuple[FactText, ...] = Field(
        max_length=20000, description="goal facts of the domain, such as on(book_1, table_4)"
    )
    search_order: tuple[Name, ...] = Field(
        (), description="places an exhaustive search visits first; then every other place"
    )
    scheduling: Scheduling = Scheduling()

    def place_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.world.places)

    def object_named(self, name: str) -> WorldObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)

    def is_random(self) -> bool:
        """Whether seeds change anything: sensor noise, movers, faults or timing jitter."""
        faults = self.faults
        return (
            self.camera.miss_probability > 0.0
            or self.camera.false_positive_rate > 0.0
            or self.movers.stochastic.rate_per_s > 0.0
            or self.simulation.jitter_fraction > 0.0
            or faults.navigation_abort > 0.0
            or faults.grasp_failure > 0.0
            or faults.place_failure > 0.0
        )
