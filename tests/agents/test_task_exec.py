"""Task execution agents: the precondition gate per scheme, the robot, effects, suspension."""

from __future__ import annotations

import pytest

from activeobs.agents.task_exec import TaskExecAgent
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domains.pddl import PddlDomain
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    SkillResult,
    SkillState,
)
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BehaviorEvent,
    BeliefChange,
    KnowledgeUpdate,
    ObservationNeed,
    ObservationOutcome,
    ObservationResult,
    SkillControl,
    SkillStateUpdate,
    StepCommand,
    StepState,
    StepStatus,
)
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import AccompanyingScheme, ReactiveScheme
from activeobs.world.pose import Pose2D
from tests.agents.conftest import Harness, change, delta, library, locators_of, make_harness, ward
from tests.conftest import on

THRESHOLD = 0.6
BOOK_AT = on("book_2", "shelf_2")
HAND_EMPTY = Fact("hand-empty", ())
FETCH = TaskStep(
    "p1.1", "fetch", ("book_2", "shelf_2"), (BOOK_AT,), max_duration_s=60.0, target_place="shelf_2"
)
PLACE = TaskStep(
    "p1.3", "place", ("book_2", "table_2"), max_duration_s=30.0, target_place="table_2"
)
GOTO = TaskStep(
    "p1.0",
    "goto_shelf",
    ("here", "shelf_2"),
    (BOOK_AT,),
    max_duration_s=70.0,
    target_place="shelf_2",
)
UNRESOLVED = TaskStep("p1.4", "goto_shelf", (), missing=("book_3",))
HERE = Pose2D(1.0, 7.0)

# Confident: seen just now. Stale: 0.9 * 2 ** (-900 / 600) = 0.32 < 0.6.
CONFIDENT = change("asserted", BOOK_AT, 0.0, 0.95, "prior")
STALE = change("asserted", BOOK_AT, -900.0, 0.9, "prior")


def make(
    behavior: str,
    scheme: ObservationScheme,
    *known: BeliefChange,
    domain: PddlDomain | None = None,
) -> Harness:
    """As the run wires them: the scheme's gate applies right before a behavior done at its
    place that relies on something observable there (fetch, not place or a navigation)."""
    domain = domain or library()
    spec = domain.task_specs[behavior]
    agent = TaskExecAgent(
        behavior,
        domain,
        scheme,
        ExponentialDecay({"on": 600.0}, 600.0),
        locators=locators_of(domain),
        threshold=THRESHOLD,
        observes_before=not spec.is_navigation and bool(spec.observable),
    )
    h = make_harness(agent)
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, *known, snapshot=True), sender="knowledge")
    return h


def dispatch(h: Harness, step: TaskStep, op: str = "dispatch") -> None:
    h.send(topics.task_command(step.behavior), StepCommand(op, step, "test"), sender="scheduler")


def states(h: Harness) -> list[tuple[str, StepState]]:
    return [
        (s.step.step_id, s.state)
        for s in h.published(topics.STEP_STATUS)
        if isinstance(s, StepStatus)
    ]


def needs(h: Harness) -> list[ObservationNeed]:
    return [n for n in h.published(topics.OBSERVATION_NEED) if isinstance(n, ObservationNeed)]


def updates(h: Harness) -> list[KnowledgeUpdate]:
    return [u for u in h.published(topics.KNOWLEDGE_UPDATE) if isinstance(u, KnowledgeUpdate)]


def controls(h: Harness) -> list[tuple[str, str]]:
    return [
        (c.goal_id, c.op) for c in h.published(topics.ROBOT_CONTROL) if isinstance(c, SkillControl)
    ]


def events(h: Harness) -> list[str]:
    return [e.event for e in h.published(topics.TRACE_BEHAVIOR) if isinstance(e, BehaviorEvent)]


def robot_state(h: Harness, goal_id: str, state: SkillState) -> None:
    h.send(topics.ROBOT_STATE, SkillStateUpdate(goal_id, state, h.clock.now_s()), sender="robot")


# --- the gate ---------------------------------------------------------------------------------


def test_active_waits_on_low_confidence_and_asks_for_a_verify() -> None:
    h = make("fetch", ActiveScheme(), STALE)
    dispatch(h, FETCH)
    assert states(h) == [("p1.1", StepState.WAITING)]
    assert h.goals() == []
    [asked] = needs(h)
    assert (asked.fact, asked.missing, asked.verify_now) == (BOOK_AT, None, False)
    assert asked.step == FETCH
    status = h.published(topics.STEP_STATUS)[0]
    assert isinstance(status, StepStatus) and "confidence 0.318 < 0.6" in status.reason
    # The verify confirmed it: the fetch starts.
    h.at(3.0)
    h.send(topics.KNOWLEDGE_DELTA, delta(3.0, change("refreshed", BOOK_AT, 3.0)))
    assert states(h)[-1] == ("p1.1", StepState.STARTED)
    [goal] = h.goals()
    assert goal.goal == PickGoal(object="book_2", place="shelf_2", nominal_s=25.0)
    assert len(needs(h)) == 1


def test_active_acts_at_once_on_a_confident_fact() -> None:
    h = make("fetch", ActiveScheme(), CONFIDENT)
    dispatch(h, FETCH)
    assert states(h) == [("p1.1", StepState.STARTED)]
    assert needs(h) == []
    assert len(h.goals()) == 1
    assert events(h) == ["start"]


def test_accompanying_verifies_right_before_fetch_even_when_confident() -> None:
    h = make("fetch", AccompanyingScheme(), CONFIDENT)
    h.at(10.0)
    dispatch(h, FETCH)
    assert states(h) == [("p1.1", StepState.WAITING)]
    [asked] = needs(h)
    assert (asked.fact, asked.missing, asked.verify_now) == (BOOK_AT, None, True)
    # A look taken before the dispatch does not count; one taken after it does.
    h.send(topics.KNOWLEDGE_DELTA, delta(10.0, change("refreshed", BOOK_AT, 9.0)))
    assert h.goals() == []
    h.send(topics.KNOWLEDGE_DELTA, delta(10.0, change("refreshed", BOOK_AT, 10.0)))
    assert states(h)[-1] == ("p1.1", StepState.STARTED)
    assert len(h.goals()) == 1


def test_a_verify_no_scan_could_do_lets_the_step_act_on_its_belief() -> None:
    h = make("fetch", AccompanyingScheme(), CONFIDENT)
    h.at(10.0)
    dispatch(h, FETCH)
    assert h.goals() == []
    outcome = ObservationOutcome(
        "verify-1",
        ObservationKind.VERIFY,
        BOOK_AT,
        ObservationResult.UNOBSERVABLE,
        10.0,
        ("shelf_2",),
        None,
        "shelf_2 not covered by 4 scans from its viewpoints",
    )
    h.send(topics.OBSERVATION_OUTCOME, outcome, sender="observation_exec.verify")
    assert states(h)[-1] == ("p1.1", StepState.STARTED)
    [goal] = h.goals()
    assert goal.goal == PickGoal(object="book_2", place="shelf_2", nominal_s=25.0)


def test_reactive_acts_on_a_stale_fact() -> None:
    h = make("fetch", ReactiveScheme(), STALE)
    dispatch(h, FETCH)
    assert states(h) == [("p1.1", StepState.STARTED)]
    assert needs(h) == []


def test_the_gate_applies_only_right_before_the_behavior_it_guards() -> None:
    # A navigation toward a stale fact drives anyway under the active scheme: the verify can
    # happen on the way, or at the shelf before the fetch.
    h = make("goto_shelf", ActiveScheme(), STALE)
    dispatch(h, GOTO)
    assert states(h) == [("p1.0", StepState.STARTED)]
    [goal] = h.goals()
    assert goal.goal == NavigateGoal(place="shelf_2")


def test_a_missing_precondition_waits_and_asks_for_a_search() -> None:
    h = make("goto_shelf", ActiveScheme())
    dispatch(h, GOTO)
    assert states(h) == [("p1.0", StepState.WAITING)]
    [asked] = needs(h)
    assert (asked.fact, asked.missing) == (BOOK_AT, "book_2")
    assert h.goals() == []
    # Unrelated knowledge changes do not ask again.
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("asserted", on("book_9", "shelf_1"), 0.0)))
    assert len(needs(h)) == 1
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("asserted", BOOK_AT, 0.0)))
    assert states(h)[-1] == ("p1.0", StepState.STARTED)


def test_an_unresolved_step_asks_for_the_missing_object() -> None:
    h = make("goto_shelf", ActiveScheme())
    dispatch(h, UNRESOLVED)
    [asked] = needs(h)
    assert (asked.fact, asked.missing, asked.verify_now) == (None, "book_3", False)
    assert states(h) == [("p1.4", StepState.WAITING)]


# --- results ----------------------------------------------------------------------------------


def test_fetch_success_reports_its_effects() -> None:
    h = make("fetch", ActiveScheme(), CONFIDENT)
    dispatch(h, FETCH)
    h.at(25.0)
    h.finish_goal(h.goals()[0], SkillState.SUCCEEDED, HERE)
    [effects] = updates(h)
    assert effects.asserted == (Fact("holding", ("book_2",)),)
    assert effects.retracted == (BOOK_AT, HAND_EMPTY)
    assert effects.t_s == 25.0
    assert states(h) == [("p1.1", StepState.STARTED), ("p1.1", StepState.SUCCEEDED)]
    assert events(h) == ["start", "end"]


def test_place_success_reports_the_book_on_the_table() -> None:
    h = make("place", ActiveScheme())
    dispatch(h, PLACE)
    [goal] = h.goals()
    assert goal.goal == PlaceGoal(place="table_2", object="book_2", nominal_s=12.0)
    h.finish_goal(goal, SkillState.SUCCEEDED, HERE)
    [effects] = updates(h)
    assert effects.asserted == (on("book_2", "table_2"), HAND_EMPTY)
    assert effects.retracted == (Fact("holding", ("book_2",)),)


# Each behavior's effects as domain.pddl writes them, without robot-at: the robot's pose says
# where it is. (behavior, args, added, deleted)
WARD_AT = Fact("at", ("patient_1", "room_1"))
PDDL_EFFECTS = [
    ("library", "goto_shelf", ("here", "shelf_2"), (), ()),
    ("library", "goto_table", ("shelf_2", "table_2"), (), ()),
    (
        "library",
        "fetch",
        ("book_2", "shelf_2"),
        (Fact("holding", ("book_2",)),),
        (BOOK_AT, HAND_EMPTY),
    ),
    (
        "library",
        "place",
        ("book_2", "table_2"),
        (on("book_2", "table_2"), HAND_EMPTY),
        (Fact("holding", ("book_2",)),),
    ),
    ("ward", "goto", ("cabinet_1", "room_1"), (), ()),
    (
        "ward",
        "take",
        ("med_1", "cabinet_1"),
        (Fact("holding", ("med_1",)),),
        (Fact("stored", ("med_1", "cabinet_1")), HAND_EMPTY),
    ),
    (
        "ward",
        "give",
        ("med_1", "patient_1", "room_1"),
        (Fact("delivered", ("med_1", "patient_1")), HAND_EMPTY),
        (Fact("holding", ("med_1",)),),
    ),
]


@pytest.mark.parametrize(
    ("domain_name", "behavior", "args", "added", "deleted"),
    PDDL_EFFECTS,
    ids=[f"{d}-{b}" for d, b, *_ in PDDL_EFFECTS],
)
def test_a_success_reports_exactly_the_pddl_effects_but_the_robots_place(
    domain_name: str,
    behavior: str,
    args: tuple[str, ...],
    added: tuple[Fact, ...],
    deleted: tuple[Fact, ...],
) -> None:
    domain = library() if domain_name == "library" else ward()
    spec = domain.task_specs[behavior]
    target = spec.target_place(args)
    # What it relies on is known with confidence: every behavior starts at once.
    step = TaskStep(
        "p1.0", behavior, args, spec.observable_preconditions(args), target_place=target
    )
    known = [change("asserted", f, 0.0, 0.95, "prior") for f in step.preconditions]
    h = make(behavior, ActiveScheme(), *known, domain=domain)
    dispatch(h, step)
    h.at(7.0)
    h.finish_goal(h.goals()[0], SkillState.SUCCEEDED, HERE)
    assert states(h)[-1] == ("p1.0", StepState.SUCCEEDED)
    reported = updates(h)
    if not added and not deleted:
        assert reported == []  # a trip changes only where the robot is
        return
    [effects] = reported
    assert (effects.asserted, effects.retracted, effects.denied) == (added, deleted, ())
    assert effects.t_s == 7.0


def test_a_hand_over_goes_to_the_recipient_and_waits_for_where_they_are() -> None:
    domain = ward()
    give = TaskStep(
        "p1.3", "give", ("med_1", "patient_1", "room_1"), (WARD_AT,), target_place="room_1"
    )
    # Nobody knows where the patient is: the hand-over waits and asks for them, located by
    # their own predicate.
    h = make("give", ActiveScheme(), domain=domain)
    dispatch(h, give)
    [asked] = needs(h)
    assert (asked.fact, asked.missing) == (WARD_AT, "patient_1")
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("asserted", WARD_AT, 0.0)))
    [goal] = h.goals()
    assert goal.goal == PlaceGoal(
        place="room_1", object="med_1", recipient="patient_1", nominal_s=5.0
    )


def test_navigation_success_reports_no_knowledge() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    h.finish_goal(h.goals()[0], SkillState.SUCCEEDED, HERE)
    assert updates(h) == []
    assert states(h)[-1] == ("p1.0", StepState.SUCCEEDED)


def test_a_failed_fetch_denies_the_fact_and_asks_for_a_search() -> None:
    h = make("fetch", ActiveScheme(), CONFIDENT)
    dispatch(h, FETCH)
    h.at(20.0)
    h.finish_goal(
        h.goals()[0],
        SkillState.FAILED,
        HERE,
        reason="book_2 is not on shelf_2",
        failure=FailureKind.ABSENT,
    )
    [denial] = updates(h)
    assert denial.denied == (BOOK_AT,)
    assert denial.asserted == () and denial.retracted == ()
    [asked] = needs(h)
    assert (asked.fact, asked.missing) == (BOOK_AT, "book_2")
    last = h.published(topics.STEP_STATUS)[-1]
    assert isinstance(last, StepStatus)
    assert last.state is StepState.FAILED and "not on shelf_2" in last.reason
    assert last.failure == "absent"
    assert events(h) == ["start", "fail"]


def test_only_an_absent_object_gives_negative_knowledge() -> None:
    h = make("place", ActiveScheme())
    dispatch(h, PLACE)
    h.finish_goal(
        h.goals()[0], SkillState.FAILED, HERE, reason="table_2 is full", failure=FailureKind.FULL
    )
    assert updates(h) == [] and needs(h) == []
    last = h.published(topics.STEP_STATUS)[-1]
    assert isinstance(last, StepStatus)
    assert (last.state, last.failure) == (StepState.FAILED, "full")


def test_a_robot_away_from_the_place_drives_there_and_tries_again() -> None:
    h = make("fetch", ActiveScheme(), CONFIDENT)
    dispatch(h, FETCH)
    first = h.goals()[0]
    h.finish_goal(
        first, SkillState.FAILED, HERE, reason="1.03 m away", failure=FailureKind.NOT_AT_PLACE
    )
    drive = h.goals()[1]
    assert drive.goal == NavigateGoal(place="shelf_2")
    assert updates(h) == [] and needs(h) == []  # not evidence about the book
    h.finish_goal(drive, SkillState.SUCCEEDED, HERE)
    again = h.goals()[2]
    assert again.goal == PickGoal(object="book_2", place="shelf_2", nominal_s=25.0)
    h.finish_goal(again, SkillState.SUCCEEDED, HERE)
    assert states(h)[-1] == ("p1.1", StepState.SUCCEEDED)
    assert events(h) == ["start", "retry", "end"]


def test_a_transient_fault_is_retried_a_bounded_number_of_times() -> None:
    h = make("fetch", ActiveScheme(), CONFIDENT)
    dispatch(h, FETCH)
    for _ in range(3):
        h.finish_goal(
            h.goals()[-1], SkillState.FAILED, HERE, reason="grasp failed", failure=FailureKind.FAULT
        )
    assert len(h.goals()) == 3  # the first try and two retries
    assert events(h) == ["start", "retry", "retry", "fail"]
    last = h.published(topics.STEP_STATUS)[-1]
    assert isinstance(last, StepStatus)
    assert (last.state, last.failure) == (StepState.FAILED, "fault")
    assert updates(h) == []


def test_a_canceled_goal_fails_the_step() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    h.finish_goal(h.goals()[0], SkillState.CANCELED, HERE, reason="canceled")
    assert states(h)[-1] == ("p1.0", StepState.FAILED)
    assert updates(h) == [] and needs(h) == []


def test_results_of_other_goals_and_duplicates_are_ignored() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    mine = h.goals()[0]
    foreign = SkillResult(
        "observation_exec.verify#1", 0.0, SkillState.SUCCEEDED, "", HERE, 0.0, 0.0
    )
    h.finish_goal(mine, SkillState.SUCCEEDED, HERE, result=foreign)
    assert states(h) == [("p1.0", StepState.STARTED)]
    h.finish_goal(mine, SkillState.SUCCEEDED, HERE)
    h.finish_goal(mine, SkillState.SUCCEEDED, HERE)  # a duplicate
    assert states(h) == [("p1.0", StepState.STARTED), ("p1.0", StepState.SUCCEEDED)]


# --- suspension, withdrawal, cancellation -------------------------------------------------------


def test_suspend_and_resume_go_to_the_robot_and_come_back_as_status() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    goal_id = h.goals()[0].goal_id
    dispatch(h, GOTO, "suspend")
    assert controls(h) == [(goal_id, "suspend")]
    assert states(h)[-1] == ("p1.0", StepState.STARTED)  # not before the robot confirms
    robot_state(h, goal_id, SkillState.SUSPENDED)
    assert states(h)[-1] == ("p1.0", StepState.SUSPENDED)
    robot_state(h, goal_id, SkillState.SUSPENDED)  # repeated: reported once
    assert [s for _, s in states(h)].count(StepState.SUSPENDED) == 1
    dispatch(h, GOTO, "resume")
    assert controls(h)[-1] == (goal_id, "resume")
    robot_state(h, goal_id, SkillState.ACTIVE)
    assert states(h)[-1] == ("p1.0", StepState.RESUMED)
    assert events(h) == ["start", "suspend", "resume"]


def test_commands_for_another_step_are_ignored() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    other = TaskStep("p9.0", "goto_shelf", ("here", "shelf_2"), target_place="shelf_2")
    dispatch(h, other, "suspend")
    dispatch(h, other, "withdraw")
    assert controls(h) == []
    assert states(h) == [("p1.0", StepState.STARTED)]


def test_a_waiting_step_is_withdrawn_without_touching_the_robot() -> None:
    h = make("goto_shelf", ActiveScheme())
    dispatch(h, GOTO)
    dispatch(h, GOTO, "withdraw")
    assert states(h)[-1] == ("p1.0", StepState.WITHDRAWN)
    assert controls(h) == []
    # Withdrawn: knowledge arriving later starts nothing.
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("asserted", BOOK_AT, 0.0)))
    assert h.goals() == []


def test_a_running_step_that_is_withdrawn_cancels_its_goal() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    dispatch(h, GOTO, "withdraw")
    assert controls(h) == [(h.goals()[0].goal_id, "cancel")]
    assert states(h)[-1] == ("p1.0", StepState.WITHDRAWN)


def test_a_navigation_stops_when_its_precondition_is_no_longer_believed() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    goal_id = h.goals()[0].goal_id
    h.at(4.0)
    h.send(
        topics.KNOWLEDGE_DELTA,
        delta(4.0, change("retracted", BOOK_AT, 4.0), change("denied", BOOK_AT, 4.0)),
    )
    assert controls(h) == [(goal_id, "cancel")]
    status = h.published(topics.STEP_STATUS)[-1]
    assert isinstance(status, StepStatus)
    assert status.state is StepState.FAILED and str(BOOK_AT) in status.reason
    assert events(h) == ["start", "cancel"]
    # The robot's CANCELED result that follows is not a second failure.
    h.finish_goal(h.goals()[0], SkillState.CANCELED, HERE, reason="canceled")
    assert [s for _, s in states(h)].count(StepState.FAILED) == 1


def test_a_suspended_navigation_is_also_stopped_when_its_fact_goes() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT)
    dispatch(h, GOTO)
    goal_id = h.goals()[0].goal_id
    dispatch(h, GOTO, "suspend")
    robot_state(h, goal_id, SkillState.SUSPENDED)
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("retracted", BOOK_AT, 0.0)))
    assert controls(h) == [(goal_id, "suspend"), (goal_id, "cancel")]
    assert states(h)[-1] == ("p1.0", StepState.FAILED)


def test_a_navigation_keeps_driving_when_an_unrelated_fact_goes() -> None:
    h = make("goto_shelf", ActiveScheme(), CONFIDENT, change("asserted", on("book_9", "x"), 0.0))
    dispatch(h, GOTO)
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, change("retracted", on("book_9", "x"), 0.0)))
    assert controls(h) == []
    assert states(h) == [("p1.0", StepState.STARTED)]
