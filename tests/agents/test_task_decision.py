"""The task decision agent: when it plans, what it plans from and for, and when the run is over.

The real library domain of the packaged scenario (and the ward of `ward/`) plans with Fast
Downward, a few tenths of a second per call; a memo, as in a run, spares the repeated plans. The
domain is subclassed only to record the planning states the agent hands it.
"""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from activeobs.agents.task_decision import TaskDecisionAgent
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState, PlanOutcome, Travel
from activeobs.domains.library.domain import LibraryDomain
from activeobs.domains.library.synthetic import straight_line_travel
from activeobs.domains.pddl import PddlDomain
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.planning import FastDownwardPlanner, TaskPlanner
from activeobs.planning.cache import PlanMemo
from activeobs.robot.skills import FailureKind
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BeliefChange,
    Decision,
    ObservationOutcome,
    ObservationResult,
    RunFinished,
    StepState,
    StepStatus,
    TaskDone,
    TaskSequence,
)
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import ReactiveScheme
from activeobs.world.pose import Pose2D
from tests.agents.conftest import Harness, change, delta, library, locators_of, make_harness, ward
from tests.conftest import on

TASKS = (on("book_1", "table_4"), on("book_2", "table_2"), on("book_3", "table_3"))
KNOWN = (
    change("asserted", on("book_1", "shelf_1"), 0.0, 0.95, "prior"),
    change("asserted", on("book_2", "shelf_2"), -900.0, 0.9, "prior"),
    change("asserted", on("book_3", "shelf_3"), -900.0, 0.9, "prior"),
)
KNOWN_PLACES = {c.fact.args[0]: c.fact.args[1] for c in KNOWN}
HAND_EMPTY = Fact("hand-empty", ())
PLANNER: TaskPlanner = FastDownwardPlanner()
MEMO = PlanMemo()


def holding(obj: str) -> Fact:
    return Fact("holding", (obj,))


class Recorder(PddlDomain):
    """The domain as it is, but every planning state it is asked to plan from is kept."""

    states: list[PlanningState]

    def plan(
        self,
        state: PlanningState,
        travel: Travel,
        planner: TaskPlanner,
        *,
        timeout_s: float,
        plan_id: str,
        memo: PlanMemo | None = None,
    ) -> PlanOutcome:
        self.states.append(state)
        return super().plan(state, travel, planner, timeout_s=timeout_s, plan_id=plan_id, memo=memo)


class RecordingLibrary(Recorder, LibraryDomain):
    pass


class RecordingWard(Recorder):
    pass


def recording(real: PddlDomain) -> Recorder:
    cls = RecordingLibrary if isinstance(real, LibraryDomain) else RecordingWard
    domain = cls(real.definition, real.scenario)
    domain.states = []
    return domain


class Maker:
    """Builds the agent on a fresh recording domain and gives it the first snapshot."""

    def __init__(self, real: PddlDomain) -> None:
        self.domain = recording(real)
        self._straight = straight_line_travel(real.scenario)

    def travel(self, pairs: Sequence[tuple[str, str]], _pose: Pose2D) -> Sequence[float]:
        return self._straight(pairs)

    def __call__(
        self,
        scheme: ObservationScheme | None = None,
        *,
        tasks: tuple[Fact, ...] = TASKS,
        known: tuple[BeliefChange, ...] = KNOWN,
    ) -> Harness:
        agent = TaskDecisionAgent(
            self.domain,
            PLANNER,
            scheme or ActiveScheme(),
            ExponentialDecay({"on": 600.0, "stored": 600.0, "at": 600.0}, 600.0),
            self.travel,
            tasks=tasks,
            locators=locators_of(self.domain),
            start_pose=Pose2D(4.5, 0.8),
            memo=MEMO,
        )
        h = make_harness(agent)
        h.send(topics.KNOWLEDGE_DELTA, delta(0.0, *known, snapshot=True), sender="knowledge")
        return h

    @property
    def planned(self) -> int:
        return len(self.domain.states)


@pytest.fixture
def make() -> Maker:
    return Maker(library())


def plans(h: Harness) -> list[TaskSequence]:
    return [s for s in h.published(topics.PLAN_SEQUENCE) if isinstance(s, TaskSequence)]


def finished(h: Harness) -> list[RunFinished]:
    return [f for f in h.published(topics.RUN_FINISHED) if isinstance(f, RunFinished)]


def done(h: Harness) -> list[TaskDone]:
    return [d for d in h.published(topics.TASK_DONE) if isinstance(d, TaskDone)]


def decisions(h: Harness) -> list[str]:
    return [d.what for d in h.published(topics.TRACE_DECISION) if isinstance(d, Decision)]


def knowledge(h: Harness, *changes: BeliefChange) -> None:
    h.send(topics.KNOWLEDGE_DELTA, delta(h.clock.now_s(), *changes), sender="knowledge")


def status(
    h: Harness, step: TaskStep, state: StepState, reason: str = "", failure: str = ""
) -> None:
    h.send(
        topics.STEP_STATUS,
        StepStatus(step, state, h.clock.now_s(), reason, failure),
        sender="task_exec",
    )


def succeed(h: Harness, *steps: TaskStep) -> None:
    """Play scheduler and executors: each step starts and succeeds."""
    for step in steps:
        status(h, step, StepState.STARTED)
        status(h, step, StepState.SUCCEEDED)


def perform(h: Harness, domain: PddlDomain, *steps: TaskStep) -> None:
    """Play scheduler, executors and knowledge: each step starts and succeeds, and what it did
    to observable facts arrives before anyone idles, as in a run."""
    for step in steps:
        status(h, step, StepState.STARTED)
        now = h.clock.now_s()
        added, deleted = domain.effects(step)
        changes = [
            change("retracted", f, now) for f in deleted if f.predicate in domain.observables
        ]
        changes += [change("asserted", f, now) for f in added if f.predicate in domain.observables]
        h.bus.publish(
            topics.STEP_STATUS, StepStatus(step, StepState.SUCCEEDED, now), sender="task_exec"
        )
        if changes:
            h.bus.publish(topics.KNOWLEDGE_DELTA, delta(now, *changes), sender="knowledge")
        h.settle()


def delivered_books(seq: TaskSequence) -> list[str]:
    return [s.args[0] for s in seq.steps if s.behavior == "place"]


def behaviors(seq: TaskSequence) -> list[str]:
    return [s.behavior for s in seq.steps]


def test_the_first_snapshot_gives_the_initial_plan(make: Maker) -> None:
    h = make()
    [p1] = plans(h)
    assert p1.plan_id == "p1" and p1.reason == "initial plan"
    assert sorted(delivered_books(p1)) == ["book_1", "book_2", "book_3"]
    assert [s.step_id for s in p1.steps] == [f"p1.{i}" for i in range(len(p1.steps))]
    fetches = {s.args for s in p1.steps if s.behavior == "fetch"}
    assert fetches == {("book_1", "shelf_1"), ("book_2", "shelf_2"), ("book_3", "shelf_3")}
    assert make.planned == 1
    assert decisions(h) == ["plan p1: 12 steps"]
    # Planned from what the scenario says the robot knows: its empty hand and the prior.
    assert make.domain.states == [library().initial_state()]


def test_a_repeated_snapshot_is_not_a_new_initial_plan(make: Maker) -> None:
    # A restarted knowledge agent replays its whole base again.
    h = make()
    h.at(5.0)
    h.send(topics.KNOWLEDGE_DELTA, delta(5.0, *KNOWN, snapshot=True), sender="knowledge")
    assert len(plans(h)) == 1
    assert make.planned == 1


def test_an_unknown_book_is_planned_last_at_a_stand_in_and_marked_missing(make: Maker) -> None:
    h = make(known=KNOWN[:2])
    [state] = make.domain.states
    assert state.unlocated == ("book_3",)
    assert on("book_3", "table_3") in state.goals
    assert not any(f.predicate == "on" and f.args[0] == "book_3" for f in state.facts)
    [p1] = plans(h)
    # The steps that go where book_3 may be (shown as '?', with no place to drive to) are
    # marked as missing it, and come after every step the known books need.
    stand_in = [s for s in p1.steps if "?" in s.args]
    assert [s.behavior for s in stand_in] == ["goto_shelf", "fetch", "goto_table"]
    assert all(s.missing == ("book_3",) for s in stand_in)
    assert [s.target_place for s in stand_in] == [None, None, "table_3"]
    assert not any(s.missing for s in p1.steps if s not in stand_in)
    first = p1.steps.index(stand_in[0])
    assert sorted(delivered_books(TaskSequence("", 0.0, p1.steps[:first], ""))) == [
        "book_1",
        "book_2",
    ]
    assert delivered_books(p1)[-1] == "book_3"


def test_several_changes_in_one_instant_give_one_replan(make: Maker) -> None:
    h = make()
    h.at(5.0)
    h.bus.publish(
        topics.KNOWLEDGE_DELTA,
        delta(5.0, change("retracted", on("book_2", "shelf_2"), 5.0)),
        sender="knowledge",
    )
    h.bus.publish(
        topics.KNOWLEDGE_DELTA,
        delta(5.0, change("retracted", on("book_3", "shelf_3"), 5.0)),
        sender="knowledge",
    )
    h.settle()
    assert [p.plan_id for p in plans(h)] == ["p1", "p2"]
    assert make.planned == 2
    p2 = plans(h)[1]
    assert "on(book_2, shelf_2) no longer believed" in p2.reason
    assert "on(book_3, shelf_3) no longer believed" in p2.reason
    # The active scheme replans at once; the lost books come back as unresolved steps.
    assert {s.missing for s in p2.steps if s.missing} == {("book_2",), ("book_3",)}
    assert make.domain.states[-1].unlocated == ("book_2", "book_3")


def test_a_refresh_or_an_unrelated_change_does_not_replan(make: Maker) -> None:
    h = make()
    h.at(5.0)
    knowledge(h, change("refreshed", on("book_2", "shelf_2"), 5.0))
    knowledge(h, change("asserted", on("book_9", "shelf_4"), 5.0))
    knowledge(h, change("denied", on("book_1", "shelf_6"), 5.0))
    assert len(plans(h)) == 1
    assert make.planned == 1


def test_a_found_book_is_planned_for(make: Maker) -> None:
    h = make(known=KNOWN[:2])
    h.at(30.0)
    knowledge(h, change("asserted", on("book_3", "shelf_6"), 30.0))
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2" and "book_3 found at shelf_6" in p2.reason
    assert ("book_3", "shelf_6") in {s.args for s in p2.steps if s.behavior == "fetch"}
    assert not any(s.missing for s in p2.steps)


def test_a_failed_step_replans_from_where_the_robot_is(make: Maker) -> None:
    h = make()
    first = plans(h)[0].steps[0]
    status(h, first, StepState.STARTED)
    assert len(plans(h)) == 1
    status(h, first, StepState.FAILED, "blocked")
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2"
    assert f"{first.behavior} {first.step_id} failed: blocked" in p2.reason
    assert p2.steps[0].args[0] == "here"
    assert make.domain.states[-1].robot_at == "here"


def test_the_running_step_is_assumed_done_in_the_next_plan(make: Maker) -> None:
    h = make()
    p1 = plans(h)[0]
    goto, fetch = p1.steps[0], p1.steps[1]
    assert (goto.behavior, fetch.behavior) == ("goto_shelf", "fetch")
    succeed(h, goto)
    status(h, fetch, StepState.STARTED)
    book = fetch.args[0]
    others = [g.args[0] for g in TASKS if g.args[0] != book]
    knowledge(h, change("retracted", on(others[0], KNOWN_PLACES[others[0]]), 0.0))
    p2 = plans(h)[-1]
    # Planned as if holding the fetched book: no fetch of it again, its place comes first.
    assert book not in [s.args[0] for s in p2.steps if s.behavior == "fetch"]
    assert p2.steps[0].behavior == "goto_table"
    assert p2.steps[1].behavior == "place" and p2.steps[1].args[0] == book


def test_the_planning_state_projects_the_robots_facts_through_the_running_step(
    make: Maker,
) -> None:
    h = make()
    goto = plans(h)[0].steps[0]
    # While the trip runs: planned from its end, nothing else changed.
    status(h, goto, StepState.STARTED)
    knowledge(h, change("retracted", on("book_3", "shelf_3"), 0.0))
    state = make.domain.states[-1]
    assert state.robot_at == "shelf_1"
    assert {HAND_EMPTY, on("book_1", "shelf_1")} <= set(state.facts)
    status(h, goto, StepState.SUCCEEDED)
    fetch = plans(h)[-1].steps[0]
    assert (fetch.behavior, fetch.args) == ("fetch", ("book_1", "shelf_1"))
    # While the fetch runs: the robot holds the book, its hand is no longer empty, and the book
    # is no longer on the shelf, whatever the knowledge base still says.
    status(h, fetch, StepState.STARTED)
    knowledge(h, change("asserted", on("book_3", "shelf_5"), 0.0))
    state = make.domain.states[-1]
    assert state.robot_at == "shelf_1"
    assert holding("book_1") in state.facts
    assert HAND_EMPTY not in state.facts and on("book_1", "shelf_1") not in state.facts
    assert on("book_1", "table_4") in state.goals and state.unlocated == ()
    status(h, fetch, StepState.SUCCEEDED)
    to_table, place = plans(h)[-1].steps[:2]
    assert (place.behavior, place.args) == ("place", ("book_1", "table_4"))
    # While the book is being placed: its task is as good as done, the hand empty again.
    succeed(h, to_table)
    status(h, place, StepState.STARTED)
    knowledge(h, change("retracted", on("book_2", "shelf_2"), 0.0))
    state = make.domain.states[-1]
    assert state.robot_at == "table_4"
    assert {HAND_EMPTY, on("book_1", "table_4")} <= set(state.facts)
    assert holding("book_1") not in state.facts
    assert set(state.goals) == {on("book_2", "table_2"), on("book_3", "table_3")}
    assert state.unlocated == ("book_2",)
    status(h, place, StepState.SUCCEEDED)
    # A step that waits for knowledge is not running: it is not assumed done.
    waiting = plans(h)[-1].steps[0]
    assert waiting.behavior == "goto_shelf" and waiting.target_place == "shelf_5"
    status(h, waiting, StepState.WAITING, "on(book_3, shelf_5) is stale")
    knowledge(h, change("asserted", on("book_2", "shelf_4"), 1.0))
    assert "book_2 found at shelf_4" in plans(h)[-1].reason
    assert make.domain.states[-1].robot_at == "table_4"


def test_a_task_is_done_when_a_steps_effects_assert_its_goal(make: Maker) -> None:
    h = make(tasks=(on("book_1", "table_4"),))
    [p1] = plans(h)
    assert behaviors(p1) == ["goto_shelf", "fetch", "goto_table", "place"]
    succeed(h, *p1.steps[:-1])
    assert done(h) == [] and finished(h) == []
    h.at(80.0)
    succeed(h, p1.steps[-1])
    [task_done] = done(h)
    assert (task_done.task, task_done.goal, task_done.step_id, task_done.t_s) == (
        "book_1",
        on("book_1", "table_4"),
        p1.steps[-1].step_id,
        80.0,
    )
    [end] = finished(h)
    assert end.success and end.delivered == ("book_1",)
    # Finished is final: a late failure plans nothing.
    status(h, p1.steps[-1], StepState.FAILED, "late")
    assert len(plans(h)) == 1 and len(finished(h)) == 1


def test_baselines_hold_the_plan_while_a_book_is_missing(make: Maker) -> None:
    h = make(ReactiveScheme())
    h.at(5.0)
    knowledge(
        h,
        change("retracted", on("book_2", "shelf_2"), 5.0),
        change("denied", on("book_2", "shelf_2"), 5.0),
    )
    assert len(plans(h)) == 1
    assert decisions(h)[-1] == "hold the plan"
    knowledge(h, change("denied", on("book_2", "shelf_6"), 6.0))
    assert len(plans(h)) == 1
    assert decisions(h).count("hold the plan") == 1  # said once, not on every change
    h.at(40.0)
    knowledge(h, change("asserted", on("book_2", "shelf_3"), 40.0))
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2"
    assert ("book_2", "shelf_3") in {s.args for s in p2.steps if s.behavior == "fetch"}
    assert make.planned == 2


def exhausted(book: str) -> ObservationOutcome:
    target = Fact("on", (book, "?"))
    return ObservationOutcome(
        "search-9", ObservationKind.SEARCH, target, ObservationResult.NOT_FOUND, 0.0
    )


def test_an_exhausted_book_is_dropped_and_the_run_fails_without_it(make: Maker) -> None:
    tasks = (on("book_1", "table_4"), on("book_3", "table_3"))
    h = make(tasks=tasks, known=KNOWN[:1])
    assert {s.missing for s in plans(h)[0].steps if s.missing} == {("book_3",)}
    h.send(topics.OBSERVATION_EXHAUSTED, exhausted("book_3"), sender="observation_decision")
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2" and "book_3 given up" in p2.reason
    assert delivered_books(p2) == ["book_1"] and not any(s.missing for s in p2.steps)
    succeed(h, *p2.steps)
    [end] = finished(h)
    assert not end.success
    assert end.delivered == ("book_1",)
    assert [g.task for g in end.given_up] == ["book_3"]
    assert end.reason.startswith("1 of 2 tasks done; given up: book_3: not found")


def test_a_held_book_is_not_dropped(make: Maker) -> None:
    h = make(tasks=(on("book_1", "table_4"),))
    p1 = plans(h)[0]
    succeed(h, *p1.steps[:2])  # goto_shelf, fetch: the robot holds book_1
    h.send(topics.OBSERVATION_EXHAUSTED, exhausted("book_1"), sender="observation_decision")
    assert len(plans(h)) == 1
    succeed(h, *p1.steps[2:])
    [end] = finished(h)
    assert end.success and end.delivered == ("book_1",)


def test_a_held_book_whose_destination_is_full_is_put_down_elsewhere_and_delivered_later(
    make: Maker,
) -> None:
    h = make(tasks=(on("book_1", "table_4"), on("book_2", "table_2")))
    p1 = plans(h)[0]
    assert delivered_books(p1) == ["book_1", "book_2"]
    goto, fetch, to_table, place = p1.steps[:4]
    perform(h, make.domain, goto, fetch, to_table)
    status(h, place, StepState.STARTED)
    status(h, place, StepState.FAILED, "table_4 is full", str(FailureKind.FULL))
    # Not to table_4 for now, and not to a shelf (the library's place puts books on tables
    # only): to another table; then book_2; book_1 waits while book_2 is left.
    state = make.domain.states[-1]
    assert holding("book_1") in state.facts and on("book_1", "table_4") not in state.goals
    p2 = plans(h)[-1]
    book, park = next(s.args for s in p2.steps if s.behavior == "place")
    assert book == "book_1" and park != "table_4" and library().place_type(park) == "table"
    assert delivered_books(p2) == ["book_1", "book_2"]
    assert not any(s.args[0] == "book_1" and s.behavior == "fetch" for s in p2.steps)
    # Park it and deliver book_2.
    perform(h, make.domain, *p2.steps)
    assert [d.task for d in done(h)] == ["book_2"] and finished(h) == []
    # Once the others are done, the parked book goes to its destination after all.
    p3 = plans(h)[-1]
    assert p3.plan_id == "p3" and "tasks left" in p3.reason
    assert [(s.behavior, s.args) for s in p3.steps if s.behavior in ("fetch", "place")] == [
        ("fetch", ("book_1", park)),
        ("place", ("book_1", "table_4")),
    ]
    perform(h, make.domain, *p3.steps)
    assert [d.task for d in done(h)] == ["book_2", "book_1"]
    [end] = finished(h)
    assert end.success and end.delivered == ("book_2", "book_1")


def test_a_destination_that_stays_full_gives_its_task_up_and_the_book_is_put_down(
    make: Maker,
) -> None:
    h = make(tasks=(on("book_1", "table_4"),))
    domain = make.domain
    for attempt in range(3):
        # Carried to table_4, which is full: put down elsewhere, fetched back, tried again.
        steps = plans(h)[-1].steps
        last = next(i for i, s in enumerate(steps) if s.args == ("book_1", "table_4"))
        perform(h, domain, *steps[:last])
        status(h, steps[last], StepState.STARTED)
        status(h, steps[last], StepState.FAILED, "table_4 is full", str(FailureKind.FULL))
        if attempt < 2:
            parked = plans(h)[-1]
            assert "book_1 given up" not in parked.reason
            perform(h, domain, *parked.steps)
    p = plans(h)[-1]
    assert "book_1 given up" in p.reason
    # Given up, it is still put down: on a table other than table_4.
    [(book, park)] = [s.args for s in p.steps if s.behavior == "place"]
    assert book == "book_1" and park != "table_4" and library().place_type(park) == "table"
    assert finished(h) == []
    perform(h, domain, *p.steps)
    [end] = finished(h)
    assert not end.success and end.delivered == () and done(h) == []
    assert "book_1: table_4 is full" in end.reason


# --- another domain ---------------------------------------------------------------------------


def delivered(med: str, patient: str) -> Fact:
    return Fact("delivered", (med, patient))


def stored(med: str, cabinet: str) -> Fact:
    return Fact("stored", (med, cabinet))


def patient_at(patient: str, room: str) -> Fact:
    return Fact("at", (patient, room))


WARD_TASKS = (delivered("med_1", "patient_1"), delivered("med_2", "patient_2"))
WARD_KNOWN = (
    change("asserted", stored("med_1", "cabinet_1"), 0.0, 0.95, "prior"),
    change("asserted", patient_at("patient_1", "room_1"), 0.0, 0.9, "prior"),
    change("asserted", stored("med_2", "cabinet_1"), 0.0, 0.95, "prior"),
    change("asserted", patient_at("patient_2", "room_2"), 0.0, 0.9, "prior"),
)


@pytest.fixture
def make_ward() -> Maker:
    return Maker(ward())


def actions(seq: TaskSequence) -> list[tuple[str, tuple[str, ...]]]:
    return [(s.behavior, s.args) for s in seq.steps]


def test_a_goal_no_scan_sees_is_done_by_the_effects_of_its_last_step(make_ward: Maker) -> None:
    h = make_ward(tasks=WARD_TASKS[:1], known=WARD_KNOWN)
    [p1] = plans(h)
    assert actions(p1) == [
        ("goto", ("here", "cabinet_1")),
        ("take", ("med_1", "cabinet_1")),
        ("goto", ("cabinet_1", "room_1")),
        ("give", ("med_1", "patient_1", "room_1")),
    ]
    perform(h, make_ward.domain, *p1.steps[:-1])
    assert done(h) == []
    perform(h, make_ward.domain, p1.steps[-1])
    [task_done] = done(h)
    assert (task_done.task, task_done.goal) == ("med_1", delivered("med_1", "patient_1"))
    # delivered(med_1, patient_1) is the robot's doing, not something it carries on: done.
    [end] = finished(h)
    assert end.success and end.delivered == ("med_1",)
    assert len(plans(h)) == 1 and make_ward.planned == 1


def test_while_a_hand_over_runs_the_next_plan_starts_from_after_it(make_ward: Maker) -> None:
    h = make_ward(tasks=WARD_TASKS, known=WARD_KNOWN)
    steps = plans(h)[0].steps
    give = next(s for s in steps if s.behavior == "give")
    assert give.args == ("med_1", "patient_1", "room_1")
    perform(h, make_ward.domain, *steps[: steps.index(give)])
    status(h, give, StepState.STARTED)
    # patient_2 walks to room_3 while med_1 is handed over.
    h.at(60.0)
    knowledge(
        h,
        change("retracted", patient_at("patient_2", "room_2"), 60.0),
        change("asserted", patient_at("patient_2", "room_3"), 60.0),
    )
    state = make_ward.domain.states[-1]
    # The hand-over is as good as done: its goal is not planned for again, med_1 is not sought
    # (it is with patient_1), and nobody is carried anywhere.
    assert state.goals == (delivered("med_2", "patient_2"),)
    assert state.unlocated == ()
    assert {HAND_EMPTY, delivered("med_1", "patient_1")} <= set(state.facts)
    assert holding("med_1") not in state.facts
    p = plans(h)[-1]
    assert [a for a in actions(p) if a[0] == "give"] == [("give", ("med_2", "patient_2", "room_3"))]
    assert finished(h) == []
    perform(h, make_ward.domain, give, *p.steps)
    assert [d.task for d in done(h)] == ["med_1", "med_2"]
    [end] = finished(h)
    assert end.success and end.delivered == ("med_1", "med_2")


def test_a_patient_who_walked_is_given_the_medicine_where_they_are_now(
    make_ward: Maker,
) -> None:
    h = make_ward(tasks=WARD_TASKS[:1], known=WARD_KNOWN)
    goto, take, *_ = plans(h)[0].steps
    perform(h, make_ward.domain, goto, take)
    h.at(20.0)
    knowledge(
        h,
        change("retracted", patient_at("patient_1", "room_1"), 20.0),
        change("asserted", patient_at("patient_1", "room_3"), 20.0),
    )
    p2 = plans(h)[-1]
    assert "at(patient_1, room_1) no longer believed" in p2.reason
    assert actions(p2) == [
        ("goto", ("cabinet_1", "room_3")),
        ("give", ("med_1", "patient_1", "room_3")),
    ]
    assert p2.steps[1].preconditions == (patient_at("patient_1", "room_3"),)
    # And with nobody knowing where they are: planned to a stand-in room, marked missing.
    h.at(30.0)
    knowledge(h, change("retracted", patient_at("patient_1", "room_3"), 30.0))
    assert make_ward.domain.states[-1].unlocated == ("patient_1",)
    p3 = plans(h)[-1]
    assert [(s.behavior, s.args, s.missing) for s in p3.steps] == [
        ("goto", ("cabinet_1", "?"), ("patient_1",)),
        ("give", ("med_1", "patient_1", "?"), ("patient_1",)),
    ]
