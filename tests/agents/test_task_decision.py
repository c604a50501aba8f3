"""The task decision agent: when it plans, what it plans for, and when the run is over.

The real library domain and Fast Downward plan (a few tenths of a second per call, and a memo
spares the repeated initial plans); the planner is wrapped to count the calls.
"""

from __future__ import annotations

import pytest
from unified_planning.model import Problem

from activeobs.agents.task_decision import TaskDecisionAgent
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact, on
from activeobs.domains.library import LibraryDomain
from activeobs.domains.library.synthetic import straight_line_travel
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.planning import FastDownwardPlanner, PlanResult, TaskPlanner
from activeobs.planning.cache import CachingPlanner
from activeobs.planning.engines import EngineOutcome, PddlFiles
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BeliefChange,
    Decision,
    ObservationOutcome,
    ObservationResult,
    RunFinished,
    StepState,
    StepStatus,
    TaskSequence,
)
from activeobs.scenario import Scenario
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import ReactiveScheme
from activeobs.world.pose import Pose2D
from tests.agents.conftest import Harness, change, delta, make_harness

TASKS = (("book_1", "table_4"), ("book_2", "table_2"), ("book_3", "table_3"))
KNOWN = (
    change("asserted", on("book_1", "shelf_1"), 0.0, 0.95, "prior"),
    change("asserted", on("book_2", "shelf_2"), -900.0, 0.9, "prior"),
    change("asserted", on("book_3", "shelf_3"), -900.0, 0.9, "prior"),
)
KNOWN_PLACES = {c.fact.args[0]: c.fact.args[1] for c in KNOWN}


class CountingPlanner(TaskPlanner):
    """Counts `solve` calls and hands them to a shared planner."""

    def __init__(self, inner: TaskPlanner) -> None:
        self._inner = inner
        self.calls = 0

    @property
    def name(self) -> str:
        return self._inner.name

    def solve(self, problem: Problem, timeout_s: float) -> PlanResult:
        self.calls += 1
        return self._inner.solve(problem, timeout_s)

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        raise NotImplementedError("CountingPlanner delegates solve()")


@pytest.fixture(scope="module")
def domain(library_scenario: Scenario) -> LibraryDomain:
    return LibraryDomain.from_scenario(library_scenario)


@pytest.fixture(scope="module")
def shared_planner() -> TaskPlanner:
    return CachingPlanner(FastDownwardPlanner())


class Maker:
    def __init__(self, domain: LibraryDomain, planner: TaskPlanner, scenario: Scenario) -> None:
        self._domain = domain
        self._shared = planner
        self._travel = straight_line_travel(scenario)
        self.planner = CountingPlanner(planner)

    def __call__(
        self,
        scheme: ObservationScheme | None = None,
        *,
        tasks: tuple[tuple[str, str], ...] = TASKS,
        known: tuple[BeliefChange, ...] = KNOWN,
    ) -> Harness:
        travel = self._travel
        agent = TaskDecisionAgent(
            self._domain,
            self.planner,
            scheme or ActiveScheme(),
            ExponentialDecay({"on": 600.0}, 600.0),
            lambda a, b, _pose: travel(a, b),
            tasks=tasks,
            start_pose=Pose2D(4.5, 0.8),
        )
        h = make_harness(agent)
        h.send(topics.KNOWLEDGE_DELTA, delta(0.0, *known, snapshot=True), sender="knowledge")
        return h


@pytest.fixture
def make(domain: LibraryDomain, shared_planner: TaskPlanner, library_scenario: Scenario) -> Maker:
    return Maker(domain, shared_planner, library_scenario)


def plans(h: Harness) -> list[TaskSequence]:
    return [s for s in h.published(topics.PLAN_SEQUENCE) if isinstance(s, TaskSequence)]


def finished(h: Harness) -> list[RunFinished]:
    return [f for f in h.published(topics.RUN_FINISHED) if isinstance(f, RunFinished)]


def decisions(h: Harness) -> list[str]:
    return [d.what for d in h.published(topics.TRACE_DECISION) if isinstance(d, Decision)]


def knowledge(h: Harness, *changes: BeliefChange) -> None:
    h.send(topics.KNOWLEDGE_DELTA, delta(h.clock.now_s(), *changes), sender="knowledge")


def status(h: Harness, step: TaskStep, state: StepState, reason: str = "") -> None:
    h.send(topics.STEP_STATUS, StepStatus(step, state, h.clock.now_s(), reason), sender="task_exec")


def delivered_books(seq: TaskSequence) -> list[str]:
    return [s.args[0] for s in seq.steps if s.behavior == "place"]


def run_through(h: Harness, seq: TaskSequence) -> None:
    """Play scheduler and executors: every step of `seq` starts and succeeds."""
    for step in seq.steps:
        status(h, step, StepState.STARTED)
        status(h, step, StepState.SUCCEEDED)


def test_the_first_snapshot_gives_the_initial_plan(make: Maker) -> None:
    h = make()
    [p1] = plans(h)
    assert p1.plan_id == "p1" and p1.reason == "initial plan"
    assert sorted(delivered_books(p1)) == ["book_1", "book_2", "book_3"]
    assert [s.step_id for s in p1.steps] == [f"p1.{i}" for i in range(len(p1.steps))]
    fetches = {s.args for s in p1.steps if s.behavior == "fetch"}
    assert fetches == {("book_1", "shelf_1"), ("book_2", "shelf_2"), ("book_3", "shelf_3")}
    assert make.planner.calls == 1
    assert decisions(h) == ["plan p1: 12 steps"]


def test_a_repeated_snapshot_is_not_a_new_initial_plan(make: Maker) -> None:
    # A restarted knowledge agent replays its whole base again.
    h = make()
    h.at(5.0)
    h.send(topics.KNOWLEDGE_DELTA, delta(5.0, *KNOWN, snapshot=True), sender="knowledge")
    assert len(plans(h)) == 1
    assert make.planner.calls == 1


def test_an_unknown_book_becomes_unresolved_steps_of_the_initial_plan(make: Maker) -> None:
    h = make(known=KNOWN[:2])
    [p1] = plans(h)
    unresolved = [s for s in p1.steps if s.missing]
    assert [s.behavior for s in unresolved] == ["goto_shelf", "fetch", "goto_table", "place"]
    assert {s.missing for s in unresolved} == {("book_3",)}
    assert p1.steps[-4:] == tuple(unresolved)  # after every step that can be planned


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
    assert make.planner.calls == 2
    p2 = plans(h)[1]
    assert "on(book_2, shelf_2) no longer believed" in p2.reason
    assert "on(book_3, shelf_3) no longer believed" in p2.reason
    # The active scheme replans at once; the lost books come back as unresolved steps.
    assert {s.missing for s in p2.steps if s.missing} == {("book_2",), ("book_3",)}


def test_a_refresh_or_an_unrelated_change_does_not_replan(make: Maker) -> None:
    h = make()
    h.at(5.0)
    knowledge(h, change("refreshed", on("book_2", "shelf_2"), 5.0))
    knowledge(h, change("asserted", on("book_9", "shelf_4"), 5.0))
    knowledge(h, change("denied", on("book_1", "shelf_6"), 5.0))
    assert len(plans(h)) == 1
    assert make.planner.calls == 1


def test_a_found_book_is_planned_for(make: Maker) -> None:
    h = make(known=KNOWN[:2])
    h.at(30.0)
    knowledge(h, change("asserted", on("book_3", "shelf_6"), 30.0))
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2" and "book_3 found on shelf_6" in p2.reason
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


def test_the_running_step_is_assumed_done_in_the_next_plan(make: Maker) -> None:
    h = make()
    p1 = plans(h)[0]
    goto, fetch = p1.steps[0], p1.steps[1]
    assert (goto.behavior, fetch.behavior) == ("goto_shelf", "fetch")
    status(h, goto, StepState.STARTED)
    status(h, goto, StepState.SUCCEEDED)
    status(h, fetch, StepState.STARTED)
    book = fetch.args[0]
    others = [b for b, _ in TASKS if b != book]
    knowledge(h, change("retracted", on(others[0], KNOWN_PLACES[others[0]]), 0.0))
    p2 = plans(h)[-1]
    # Planned as if holding the fetched book: no fetch of it again, its place comes first.
    assert book not in [s.args[0] for s in p2.steps if s.behavior == "fetch"]
    assert p2.steps[0].behavior == "goto_table"
    assert p2.steps[1].behavior == "place" and p2.steps[1].args[0] == book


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
    assert make.planner.calls == 2


def test_a_run_finishes_when_every_delivery_is_placed(make: Maker) -> None:
    h = make(tasks=(("book_1", "table_4"),))
    [p1] = plans(h)
    assert [s.behavior for s in p1.steps] == ["goto_shelf", "fetch", "goto_table", "place"]
    for step in p1.steps[:-1]:
        status(h, step, StepState.STARTED)
        status(h, step, StepState.SUCCEEDED)
    assert finished(h) == []
    status(h, p1.steps[-1], StepState.STARTED)
    status(h, p1.steps[-1], StepState.SUCCEEDED)
    [done] = finished(h)
    assert done.success and done.delivered == ("book_1",)
    # Finished is final: a late failure plans nothing.
    status(h, p1.steps[-1], StepState.FAILED, "late")
    assert len(plans(h)) == 1 and len(finished(h)) == 1


def exhausted(book: str) -> ObservationOutcome:
    target = Fact("on", (book, "?"))
    return ObservationOutcome(
        "search-9", ObservationKind.SEARCH, target, ObservationResult.NOT_FOUND, 0.0
    )


def test_an_exhausted_book_is_dropped_and_the_run_fails_without_it(make: Maker) -> None:
    h = make(tasks=(("book_1", "table_4"), ("book_3", "table_3")), known=KNOWN[:1])
    assert {s.missing for s in plans(h)[0].steps if s.missing} == {("book_3",)}
    h.send(topics.OBSERVATION_EXHAUSTED, exhausted("book_3"), sender="observation_decision")
    p2 = plans(h)[-1]
    assert p2.plan_id == "p2" and "book_3 given up" in p2.reason
    assert delivered_books(p2) == ["book_1"] and not any(s.missing for s in p2.steps)
    run_through(h, p2)
    [done] = finished(h)
    assert not done.success
    assert done.delivered == ("book_1",)
    assert [g.task for g in done.given_up] == ["book_3"]
    assert done.reason.startswith("1 of 2 tasks done; given up: book_3: not found")


def test_a_held_book_is_not_dropped(make: Maker) -> None:
    h = make(tasks=(("book_1", "table_4"),))
    p1 = plans(h)[0]
    for step in p1.steps[:2]:  # goto_shelf, fetch: the robot holds book_1
        status(h, step, StepState.STARTED)
        status(h, step, StepState.SUCCEEDED)
    h.send(topics.OBSERVATION_EXHAUSTED, exhausted("book_1"), sender="observation_decision")
    assert len(plans(h)) == 1
    run_through(h, TaskSequence("p1", 0.0, p1.steps[2:], "rest"))
    [done] = finished(h)
    assert done.success and done.delivered == ("book_1",)
