"""Typed messages between agents.

Every payload is an immutable msgspec Struct with a tag, so a message can be encoded, sent to
another process and decoded back into the same value. Agents share nothing but these values.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import StrEnum
from typing import Protocol, TypeVar

import msgspec

from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.robot.skills import ScanReport, SkillFeedback, SkillGoal, SkillResult, SkillState
from activeobs.world.pose import Pose2D

SCHEMA_VERSION = 1


# --- knowledge -------------------------------------------------------------------------------


class BeliefChange(msgspec.Struct, frozen=True, tag="belief_change"):
    """One change to the knowledge base, with what a replica needs to replay it."""

    kind: str  # asserted | refreshed | retracted | denied
    fact: Fact
    source: str
    t_s: float
    confidence: float
    reason: str = ""


class KnowledgeDelta(msgspec.Struct, frozen=True, tag="knowledge_delta"):
    t_s: float
    changes: tuple[BeliefChange, ...]
    snapshot: bool = False  # True: the first delta, replaying the whole base


class KnowledgeUpdate(msgspec.Struct, frozen=True, tag="knowledge_update"):
    """Evidence from an execution agent: a scan, or the effects of a task behavior."""

    t_s: float
    reason: str
    scan: ScanReport | None = None
    asserted: tuple[Fact, ...] = ()
    denied: tuple[Fact, ...] = ()
    retracted: tuple[Fact, ...] = ()


class StaleFact(msgspec.Struct, frozen=True, tag="stale_fact"):
    fact: Fact
    t_s: float
    confidence: float


# --- task decision and scheduling -------------------------------------------------------------


class TaskSequence(msgspec.Struct, frozen=True, tag="task_sequence"):
    """A planned task behavior sequence; it replaces every step not yet started."""

    plan_id: str
    t_s: float
    steps: tuple[TaskStep, ...]
    reason: str


class StepState(StrEnum):
    WAITING = "waiting"  # dispatched, but a precondition is missing or stale
    STARTED = "started"
    SUSPENDED = "suspended"
    RESUMED = "resumed"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    WITHDRAWN = "withdrawn"


class StepStatus(msgspec.Struct, frozen=True, tag="step_status"):
    step: TaskStep
    state: StepState
    t_s: float
    reason: str = ""
    failure: str = ""  # FAILED: an activeobs.robot.skills.FailureKind value, or "" (canceled)


class StepCommand(msgspec.Struct, frozen=True, tag="step_command"):
    """From the scheduler to a task execution agent."""

    op: str  # dispatch | suspend | resume | withdraw
    step: TaskStep
    reason: str = ""


class TaskDone(msgspec.Struct, frozen=True, tag="task_done"):
    """The robot made a task's goal true (its last step's effects)."""

    task: str
    goal: Fact
    step_id: str
    t_s: float


class GivenUp(msgspec.Struct, frozen=True):
    """A task the robot gave up, and why."""

    task: str  # the object whose task it was
    reason: str
    t_s: float


class RunFinished(msgspec.Struct, frozen=True, tag="run_finished"):
    t_s: float
    success: bool
    delivered: tuple[str, ...]
    reason: str
    given_up: tuple[GivenUp, ...] = ()


class AgentWait(msgspec.Struct, frozen=True):
    """One agent at the end of a stalled run: what it waits for, what it last said."""

    agent: str
    waiting_for: str
    last_topic: str
    last_t_s: float


class RunStalled(msgspec.Struct, frozen=True, tag="run_stalled"):
    """The runtime's watchdog: the robot idled `idle_s` with the run unfinished."""

    t_s: float
    idle_s: float
    agents: tuple[AgentWait, ...]


# --- observation ------------------------------------------------------------------------------


class ObservationNeed(msgspec.Struct, frozen=True, tag="observation_need"):
    """A task execution agent asks for an observation decision about its step."""

    step: TaskStep
    fact: Fact | None  # the precondition in question; None: the missing object's place
    missing: str | None  # the object whose place is unknown, for pi_s
    verify_now: bool  # the scheme asks to verify right before the behavior
    t_s: float


class ObservationAssignment(msgspec.Struct, frozen=True, tag="observation_assignment"):
    goal: ObservationGoal


class ObservationWithdrawal(msgspec.Struct, frozen=True, tag="observation_withdrawal"):
    obs_id: str
    reason: str


class ObservationResult(StrEnum):
    CONFIRMED = "confirmed"  # verify: the fact holds
    REFUTED = "refuted"  # verify: the fact does not hold
    FOUND = "found"  # search: the object was seen
    NOT_FOUND = "not_found"  # search: every candidate covered, object not seen
    PARTIAL = "partial"  # search: some candidates covered, more remain
    ABORTED = "aborted"
    # verify: no viewpoint's scan covered the place (a map whose viewpoints are wrong); the
    # robot acts on its belief instead
    UNOBSERVABLE = "unobservable"


class ObservationOutcome(msgspec.Struct, frozen=True, tag="observation_outcome"):
    obs_id: str
    kind: ObservationKind
    target: Fact
    result: ObservationResult
    t_s: float
    places_scanned: tuple[str, ...] = ()
    found_at: str | None = None
    reason: str = ""


class ScheduleRequest(msgspec.Struct, frozen=True, tag="schedule_request"):
    """An observation execution agent asks for the robot.

    travel_s: the requester's estimate of driving to `end_pose` (None: it observes from where
    the robot is); work_s: the observation's own time there (turn and scan). The scheduler
    recomputes travel itself from the map before it admits the request.
    """

    request_id: str
    requester: str
    obs_id: str
    kind: ObservationKind
    travel_s: float
    work_s: float
    end_pose: Pose2D | None
    blocking: bool
    t_s: float


class ScheduleReply(msgspec.Struct, frozen=True, tag="schedule_reply"):
    request_id: str
    granted: bool
    reason: str
    t_s: float


class ScheduleRelease(msgspec.Struct, frozen=True, tag="schedule_release"):
    request_id: str
    t_s: float


class SchedulePreempt(msgspec.Struct, frozen=True, tag="schedule_preempt"):
    """The scheduler takes the robot back. `soft`: finish the place being observed first."""

    request_id: str
    reason: str
    soft: bool
    t_s: float


# --- robot skill bridge -----------------------------------------------------------------------


class SkillRequest(msgspec.Struct, frozen=True, tag="skill_request"):
    goal_id: str  # chosen by the client, unique per client
    client: str
    goal: SkillGoal


class SkillControl(msgspec.Struct, frozen=True, tag="skill_control"):
    goal_id: str
    op: str  # cancel | suspend | resume


class SkillStateUpdate(msgspec.Struct, frozen=True, tag="skill_state"):
    goal_id: str
    state: SkillState
    t_s: float
    reason: str = ""


class BridgedFeedback(msgspec.Struct, frozen=True, tag="bridged_feedback"):
    feedback: SkillFeedback
    goal: SkillGoal


class BridgedResult(msgspec.Struct, frozen=True, tag="bridged_result"):
    result: SkillResult
    goal: SkillGoal


class RobotPose(msgspec.Struct, frozen=True, tag="robot_pose"):
    """The robot's pose while no goal runs: at start, before any feedback."""

    t_s: float
    pose: Pose2D


# --- trace ------------------------------------------------------------------------------------


class BehaviorEvent(msgspec.Struct, frozen=True, tag="behavior_event"):
    """A behavior's lifecycle, for the run trace and the metrics."""

    behavior_id: str
    category: str  # task | observation
    name: str  # the domain's behavior names, verify, search
    args: tuple[str, ...]
    event: str  # start | suspend | resume | end | fail | withdraw
    t_s: float
    reason: str = ""
    max_duration_s: float | None = None


class Decision(msgspec.Struct, frozen=True, tag="decision"):
    """A decision and its reason, for the run trace."""

    agent: str
    what: str
    reason: str
    t_s: float


Payload = (
    BeliefChange
    | KnowledgeDelta
    | KnowledgeUpdate
    | StaleFact
    | TaskSequence
    | StepStatus
    | StepCommand
    | RunFinished
    | TaskDone
    | RunStalled
    | ObservationNeed
    | ObservationAssignment
    | ObservationWithdrawal
    | ObservationOutcome
    | ScheduleRequest
    | ScheduleReply
    | ScheduleRelease
    | SchedulePreempt
    | SkillRequest
    | SkillControl
    | SkillStateUpdate
    | BridgedFeedback
    | BridgedResult
    | RobotPose
    | BehaviorEvent
    | Decision
)


class Envelope(msgspec.Struct, frozen=True):
    topic: str
    sender: str
    seq: int
    t_s: float
    payload: Payload
    reply_to: str = ""  # set on a request: where the reply goes
    schema_version: int = SCHEMA_VERSION


_ENCODER = msgspec.msgpack.Encoder()
_DECODER = msgspec.msgpack.Decoder(Envelope)
_JSON_ENCODER = msgspec.json.Encoder()


class MessageError(ValueError):
    """A message that cannot be decoded or has the wrong schema version."""


def encode(envelope: Envelope) -> bytes:
    return _ENCODER.encode(envelope)


class Versioned(Protocol):
    @property
    def schema_version(self) -> int: ...


V = TypeVar("V", bound=Versioned)


def decode_versioned(
    decoder: msgspec.msgpack.Decoder[V], data: bytes, what: str, origin: Callable[[V], str]
) -> V:
    """Decode `data`, or raise MessageError saying what it is and, if known, where from."""
    try:
        value = decoder.decode(data)
    except msgspec.DecodeError as exc:
        raise MessageError(f"undecodable {what}: {exc}") from None
    if value.schema_version != SCHEMA_VERSION:
        raise MessageError(
            f"{what} {origin(value)} has schema version {value.schema_version}, "
            f"expected {SCHEMA_VERSION}"
        )
    return value


def decode(data: bytes) -> Envelope:
    return decode_versioned(_DECODER, data, "message", lambda e: f"from {e.sender} on {e.topic}")


def to_json(value: object) -> bytes:
    return _JSON_ENCODER.encode(value)
