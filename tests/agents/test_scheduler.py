from __future__ import annotations

from collections.abc import Callable

from activeobs.agents.scheduler import SchedulerAgent
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.robot.skills import NavigateGoal, SkillFeedback
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BridgedFeedback,
    Envelope,
    ScheduleRelease,
    ScheduleReply,
    ScheduleRequest,
    StepCommand,
    StepState,
    StepStatus,
    TaskSequence,
)
from activeobs.world.pose import Pose2D
from tests.agents.conftest import FlatMap, Harness, library
from tests.conftest import on

PLACES = {"shelf_a": Pose2D(10.0, 0.0), "table_b": Pose2D(20.0, 0.0)}
GOTO = TaskStep(
    "p1.0",
    "goto_shelf",
    ("here", "shelf_a"),
    (on("book", "shelf_a"),),
    estimate_s=10.0,
    max_duration_s=30.0,
    target_place="shelf_a",
)
FETCH = TaskStep(
    "p1.1",
    "fetch",
    ("book", "shelf_a"),
    (on("book", "shelf_a"),),
    estimate_s=25.0,
    max_duration_s=60.0,
    target_place="shelf_a",
)


def make(harness: Callable[..., Harness]) -> Harness:
    # The library's navigations are the behaviors an observation may suspend.
    agent = SchedulerAgent(
        FlatMap(PLACES, {}), navigations=library().navigations(), safety_margin_s=2.0
    )
    h = harness(agent)
    h.send(topics.PLAN_SEQUENCE, TaskSequence("p1", 0.0, (GOTO, FETCH), "test"))
    return h


def commands(h: Harness) -> list[tuple[str, str]]:
    return [(c.op, c.step.step_id) for c in h.published("task/") if isinstance(c, StepCommand)]


def pose_at(h: Harness, x: float) -> None:
    fb = SkillFeedback("g", h.clock.now_s(), Pose2D(x, 0.0), 0.0, 0.0)
    h.send(topics.ROBOT_FEEDBACK, BridgedFeedback(fb, NavigateGoal(place="shelf_a")))


def request(h: Harness, end: Pose2D | None, work_s: float = 8.0) -> list[ScheduleReply]:
    replies: list[ScheduleReply] = []

    def got(envelope: Envelope) -> None:
        assert isinstance(envelope.payload, ScheduleReply)
        replies.append(envelope.payload)

    req = ScheduleRequest(
        "r1",
        "observation_exec.verify",
        "verify-1",
        ObservationKind.VERIFY,
        0.0,
        work_s,
        end,
        False,
        h.clock.now_s(),
    )
    h.request(topics.SCHEDULE_REQUEST, req, got)
    return replies


def test_dispatches_in_order_and_waits_for_success(harness: Callable[..., Harness]) -> None:
    h = make(harness)
    assert commands(h) == [("dispatch", "p1.0")]
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.STARTED, 0.0))
    assert commands(h) == [("dispatch", "p1.0")]
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.SUCCEEDED, 10.0))
    assert commands(h) == [("dispatch", "p1.0"), ("dispatch", "p1.1")]


def test_fitting_observation_suspends_then_grants_then_resumes(
    harness: Callable[..., Harness],
) -> None:
    h = make(harness)
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.STARTED, 0.0))
    h.at(2.0)
    pose_at(h, 2.0)
    # 2 elapsed + 3 there + 8 scan + 5 back to shelf_a + 2 margin = 20 <= 30
    replies = request(h, Pose2D(5.0, 0.0))
    assert replies == []  # not before the task behavior confirms it is suspended
    assert commands(h)[-1] == ("suspend", "p1.0")
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.SUSPENDED, 2.0))
    assert len(h.published(topics.TRACE_DECISION)) == 1
    granted = [e.payload for e in h.sent if isinstance(e.payload, ScheduleReply)]
    assert granted and granted[0].granted and "20.0 <= 30.0" in granted[0].reason
    h.send(topics.SCHEDULE_RELEASE, ScheduleRelease("r1", 13.0))
    assert commands(h)[-1] == ("resume", "p1.0")


def test_observation_that_would_overrun_is_denied(harness: Callable[..., Harness]) -> None:
    h = make(harness)
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.STARTED, 0.0))
    h.at(10.0)
    pose_at(h, 5.0)
    # 10 elapsed + 5 there (to x=0) + 8 + 10 back + 2 = 35 > 30
    replies = request(h, Pose2D(0.0, 0.0))
    assert len(replies) == 1 and not replies[0].granted
    assert "35.0 > 30.0" in replies[0].reason
    assert ("suspend", "p1.0") not in commands(h)


def test_fetch_is_never_suspended(harness: Callable[..., Harness]) -> None:
    h = make(harness)
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.STARTED, 0.0))
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.SUCCEEDED, 10.0))
    h.send(topics.STEP_STATUS, StepStatus(FETCH, StepState.STARTED, 10.0))
    replies = request(h, None)
    assert len(replies) == 1 and not replies[0].granted
    assert "fetch cannot be suspended" in replies[0].reason


def test_waiting_step_lets_a_blocking_observation_run(harness: Callable[..., Harness]) -> None:
    h = make(harness)
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.WAITING, 0.0, "unknown"))
    replies = request(h, Pose2D(50.0, 0.0))
    assert len(replies) == 1 and replies[0].granted


def test_preempts_when_the_way_back_no_longer_fits(harness: Callable[..., Harness]) -> None:
    h = make(harness)
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.STARTED, 0.0))
    pose_at(h, 0.0)
    request(h, Pose2D(2.0, 0.0))
    h.send(topics.STEP_STATUS, StepStatus(GOTO, StepState.SUSPENDED, 0.0))
    h.at(5.0)
    pose_at(h, 2.0)
    assert preempts(h) == []
    # The observation overran: at t=20 the robot still needs 8 s to shelf_a; 20 + 8 + 1 >= 30.
    h.at(21.0)
    assert len(preempts(h)) == 1


def preempts(h: Harness) -> list[Envelope]:
    return [e for e in h.sent if e.topic.startswith("schedule/preempt/")]
