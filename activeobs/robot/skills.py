"""Robot skills as goal / feedback / result, shaped like ROS 2 actions.

A backend (the simulator, or a bridge to Nav2 and MoveIt on a real robot) implements
`RobotSkills`. Agents never touch a backend directly: they reach it through the bus
(`activeobs.runtime.skill_server`), so a backend can live in another process.

All values here are immutable msgspec Structs, so they can cross a process boundary as they are.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Protocol

import msgspec

from activeobs.world.pose import Pose2D


class NavigateGoal(msgspec.Struct, frozen=True, tag="navigate"):
    """Drive to a named place's access pose, or to an explicit pose. Exactly one is set."""

    place: str | None = None
    pose: Pose2D | None = None


class ScanGoal(msgspec.Struct, frozen=True, tag="scan"):
    """Turn towards `place` (None: keep the current view) and look for markers. `nominal_s`:
    how long the scan should take (a simulator takes it, with its jitter)."""

    place: str | None = None
    nominal_s: float = 0.0


class PickGoal(msgspec.Struct, frozen=True, tag="pick"):
    """Pick `object` up from `place`, where the robot stands."""

    object: str
    place: str
    nominal_s: float = 0.0


class PlaceGoal(msgspec.Struct, frozen=True, tag="place"):
    """Put a carried `object` down on `place` (with no name: the only one carried), or hand
    it to `recipient` there."""

    place: str
    object: str | None = None
    recipient: str | None = None
    nominal_s: float = 0.0


SkillGoal = NavigateGoal | ScanGoal | PickGoal | PlaceGoal


class SkillState(StrEnum):
    ACTIVE = "active"
    SUSPENDED = "suspended"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELED = "canceled"

    @property
    def is_terminal(self) -> bool:
        return self in (SkillState.SUCCEEDED, SkillState.FAILED, SkillState.CANCELED)


class FailureKind(StrEnum):
    """Why a skill failed. Only ABSENT says something about where objects are."""

    ABSENT = "absent"  # the object is not where the goal says
    NOT_AT_PLACE = "not_at_place"  # the robot is not where the skill must start
    UNREACHABLE = "unreachable"  # no collision-free path to the goal
    FULL = "full"  # the place has no free slot
    FAULT = "fault"  # the skill itself failed (navigation aborted, grasp or place failed)
    INVALID = "invalid"  # the goal cannot run now (already holding, nothing held, bad names)

    @property
    def transient(self) -> bool:
        """Trying the same goal again may succeed."""
        return self is FailureKind.FAULT


class MarkerSighting(msgspec.Struct, frozen=True):
    """A marker seen by a scan: whose it is (an object or a person), and the place it was at."""

    marker_id: int
    object: str
    place: str


class ScanReport(msgspec.Struct, frozen=True):
    """Everything one scan saw, and the places it covered completely.

    A covered place with no sighting of an object is evidence that the object is not there.
    """

    t_s: float
    pose: Pose2D
    sightings: tuple[MarkerSighting, ...]
    places_covered: tuple[str, ...]


class SkillFeedback(msgspec.Struct, frozen=True, tag="feedback"):
    goal_id: str
    t_s: float
    pose: Pose2D
    elapsed_s: float
    distance_m: float


class SkillResult(msgspec.Struct, frozen=True, tag="result"):
    goal_id: str
    t_s: float
    state: SkillState
    reason: str
    pose: Pose2D
    elapsed_s: float
    distance_m: float
    scan: ScanReport | None = None
    failure: FailureKind | None = None  # set when `state` is FAILED


SkillEvent = SkillFeedback | SkillResult


class SkillError(Exception):
    """A request the backend cannot accept (unknown goal id, suspending a pick...)."""


class RobotSkills(Protocol):
    """What a robot backend offers. One goal runs at a time; navigation can be suspended.

    While a navigation is suspended the robot may run other goals; `resume` then drives from
    wherever the robot is to the original goal.
    """

    def send_goal(self, goal: SkillGoal) -> str:
        """Start a goal and return its id. Raises SkillError if another goal is active."""
        ...

    def cancel(self, goal_id: str) -> None: ...

    def suspend(self, goal_id: str) -> None: ...

    def resume(self, goal_id: str) -> None: ...

    def state(self, goal_id: str) -> SkillState: ...

    def poll(self) -> list[SkillEvent]:
        """Feedback and results since the last poll, in time order."""
        ...

    def pose(self) -> Pose2D: ...
