"""The library domain through the generic PddlDomain: states to problems, plans to task steps."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from unified_planning.io import PDDLWriter

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState, Travel
from activeobs.domains.pddl import PddlDomain
from activeobs.planning import (
    EngineOutcome,
    FastDownwardPlanner,
    PddlFiles,
    PlannedAction,
    PlanStatus,
    TaskPlanner,
)
from activeobs.robot.skills import NavigateGoal, PickGoal, PlaceGoal

HERE = "here"
UNITS_PER_S = 10
PAPER_GOALS = {"book_1": "table_4", "book_2": "table_2", "book_3": "table_3"}
PRIOR_PLACES = {"book_1": "shelf_1", "book_2": "shelf_2", "book_3": "shelf_3"}
EMPTY_HAND = Fact("hand-empty", ())


def on(book: str, place: str) -> Fact:
    return Fact("on", (book, place))


class NoEngine(TaskPlanner):
    """Fails the test if a planning process would be started."""

    @property
    def name(self) -> str:
        return "no-engine"

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        raise AssertionError("the engine should not run")


def state(
    *,
    robot_at: str = HERE,
    places: dict[str, str] | None = None,
    goals: dict[str, str] | None = None,
    holding: str | None = None,
    unlocated: tuple[str, ...] = (),
) -> PlanningState:
    places = PRIOR_PLACES if places is None else places
    goals = PAPER_GOALS if goals is None else goals
    facts = [on(b, p) for b, p in places.items()]
    facts.append(EMPTY_HAND if holding is None else Fact("holding", (holding,)))
    return PlanningState(
        robot_at, tuple(facts), tuple(on(b, t) for b, t in goals.items()), unlocated
    )


def deliveries(steps: Sequence[TaskStep]) -> dict[str, str]:
    return {s.args[0]: s.args[1] for s in steps if s.behavior == "place" and not s.missing}


def one(travel: Travel, a: str, b: str) -> float:
    return float(travel([(a, b)])[0])


def cost_units(travel: Travel, a: str, b: str) -> int:
    return round(one(travel, a, b) * UNITS_PER_S)


def plan(
    domain: PddlDomain,
    start: PlanningState,
    travel: Travel,
    planner: TaskPlanner,
    plan_id: str = "p1",
):
    outcome = domain.plan(start, travel, planner, timeout_s=30.0, plan_id=plan_id)
    return outcome.result, outcome.steps


# -- the paper's three deliveries --------------------------------------------------------------


def test_prior_knowledge_plans_the_three_deliveries(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    assert library.initial_state() == state()
    result, steps = plan(library, library.initial_state(), travel, planner)
    assert result.status is PlanStatus.SOLVED
    assert len(steps) == 12
    assert deliveries(steps) == PAPER_GOALS
    assert [s.step_id for s in steps] == [f"p1.{i}" for i in range(12)]
    assert [s.behavior for s in steps] == ["goto_shelf", "fetch", "goto_table", "place"] * 3
    for goto, fetch, trip, place in (steps[i : i + 4] for i in range(0, 12, 4)):
        book, shelf = fetch.args
        assert goto.target_place == fetch.target_place == shelf == PRIOR_PLACES[book]
        # A trip relies on what the step it is made for relies on.
        assert goto.preconditions == fetch.preconditions == (on(book, shelf),)
        assert trip.target_place == place.target_place == PAPER_GOALS[book]
        assert trip.preconditions == place.preconditions == ()
        assert goto.estimate_s == one(travel, *goto.args)
        assert trip.estimate_s == one(travel, *trip.args)
        assert (fetch.estimate_s, place.estimate_s) == (25.0, 12.0)
        assert [s.max_duration_s for s in (goto, fetch, trip, place)] == [70.0, 60.0, 70.0, 30.0]
        assert all(s.missing == () for s in (goto, fetch, trip, place))
    # Consecutive trips join up: each starts where the last one ended.
    trips = [s for s in steps if s.behavior.startswith("goto")]
    assert trips[0].args[0] == HERE
    assert all(a.args[1] == b.args[0] for a, b in itertools.pairwise(trips))


def test_the_order_of_deliveries_minimizes_travel(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    result, steps = plan(library, state(), travel, planner)

    def order_cost(order: tuple[str, ...]) -> int:
        stops = [
            HERE,
            *itertools.chain.from_iterable((PRIOR_PLACES[b], PAPER_GOALS[b]) for b in order),
        ]
        return sum(cost_units(travel, a, b) for a, b in itertools.pairwise(stops))

    best = min(order_cost(order) for order in itertools.permutations(PAPER_GOALS))
    durations = library.scenario.durations_s
    per_delivery = round((durations["fetch"] + durations["place"]) * UNITS_PER_S)
    assert result.cost == best + per_delivery * len(PAPER_GOALS)
    trips = sum(cost_units(travel, *s.args) for s in steps if s.behavior.startswith("goto"))
    assert trips == best


def test_holding_a_book_delivers_it_first(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    places = {b: p for b, p in PRIOR_PLACES.items() if b != "book_1"}
    held = state(robot_at="shelf_1", places=places, holding="book_1")
    result, steps = plan(library, held, travel, planner, "p2")
    assert result.status is PlanStatus.SOLVED
    assert len(steps) == 10
    assert (steps[0].behavior, steps[0].args) == ("goto_table", ("shelf_1", "table_4"))
    assert (steps[1].behavior, steps[1].args) == ("place", ("book_1", "table_4"))
    assert deliveries(steps) == PAPER_GOALS


def test_from_a_table_with_an_empty_hand(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    at_table = state(robot_at="table_2", places={"book_3": "shelf_3"}, goals={"book_3": "table_3"})
    _, steps = plan(library, at_table, travel, planner, "p3")
    assert [(s.behavior, s.args) for s in steps] == [
        ("goto_shelf", ("table_2", "shelf_3")),
        ("fetch", ("book_3", "shelf_3")),
        ("goto_table", ("shelf_3", "table_3")),
        ("place", ("book_3", "table_3")),
    ]


def test_an_unlocated_book_gets_steps_marked_missing_after_the_others(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    places = {"book_1": "shelf_1", "book_2": "shelf_3"}
    missing = state(places=places, unlocated=("book_3",))
    result, steps = plan(library, missing, travel, planner, "p4")
    assert result.status is PlanStatus.SOLVED
    assert len(result.actions) == 8
    assert deliveries(steps[:8]) == {"book_1": "table_4", "book_2": "table_2"}
    unresolved = steps[8:]
    assert [s.step_id for s in unresolved] == ["p4.8", "p4.9", "p4.10", "p4.11"]
    # The plan continues from where the first part leaves the robot, with book_3 at a stand-in
    # for the first place a search looks at (shelf_6): a '?' in the steps, which miss book_3.
    assert [(s.behavior, s.args, s.target_place) for s in unresolved] == [
        ("goto_shelf", ("table_2", "?"), None),
        ("fetch", ("book_3", "?"), None),
        ("goto_table", ("?", "table_3"), "table_3"),
        ("place", ("book_3", "table_3"), "table_3"),
    ]
    assert [s.missing for s in unresolved] == [("book_3",)] * 3 + [()]
    assert unresolved[0].estimate_s == one(travel, "table_2", "shelf_6")
    assert unresolved[2].estimate_s == one(travel, "shelf_6", "table_3")
    assert [s.max_duration_s for s in unresolved] == [70.0, 60.0, 70.0, 30.0]
    assert all(s.preconditions == () for s in unresolved)  # nothing real to rely on
    assert all(not s.missing for s in steps[:8])


def test_nothing_located_plans_only_the_stand_ins(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    lost = state(places={}, unlocated=tuple(PAPER_GOALS))
    result, steps = plan(library, lost, travel, planner, "p5")
    assert result.status is PlanStatus.SOLVED
    assert result.actions == ()  # the first part had no goal: no engine was started for it
    assert len(steps) == 12
    fetched = [s.args[0] for s in steps if s.behavior == "fetch"]
    assert sorted(fetched) == sorted(PAPER_GOALS)
    assert all(s.missing for s in steps if s.behavior != "place")


def test_zero_goals_give_an_empty_plan(library: PddlDomain, travel: Travel) -> None:
    result, steps = plan(library, state(goals={}), travel, NoEngine(), "p6")
    assert result.status is PlanStatus.SOLVED
    assert (result.actions, steps) == ((), ())


def test_a_book_already_on_its_table_needs_no_steps(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    done = state(places={**PRIOR_PLACES, "book_1": "table_4"})
    _, steps = plan(library, done, travel, planner, "p7")
    assert len(steps) == 8
    assert all("book_1" not in s.args for s in steps)


def test_same_state_same_problem_same_steps(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    texts = {PDDLWriter(library.build_problem(state(), travel)[0]).get_problem() for _ in range(2)}
    assert len(texts) == 1
    assert plan(library, state(), travel, planner)[1] == plan(library, state(), travel, planner)[1]


def test_travel_costs_are_asked_once_for_useful_trips_only(
    library: PddlDomain, travel: Travel
) -> None:
    calls: list[list[tuple[str, str]]] = []

    def recording(pairs: Sequence[tuple[str, str]]) -> Sequence[float]:
        calls.append(list(pairs))
        return travel(pairs)

    library.build_problem(state(), recording)
    shelves, tables = set(PRIOR_PLACES.values()), set(PAPER_GOALS.values())
    expected = (
        {(HERE, p) for p in shelves | tables}
        | {(s, t) for s in shelves for t in tables}
        | {(t, s) for s in shelves for t in tables}
    )
    [asked] = calls  # one batched call
    assert asked == sorted(asked)  # deterministic order
    assert set(asked) == expected and len(asked) == len(expected)


def test_an_unreachable_shelf_leaves_its_book_unplannable(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner
) -> None:
    def blocked(pairs: Sequence[tuple[str, str]]) -> list[float]:
        return [math.inf if "shelf_1" in p else one(travel, *p) for p in pairs]

    result, steps = plan(library, state(goals={"book_1": "table_4"}), blocked, planner, "p8")
    assert result.status is PlanStatus.UNSOLVABLE
    assert steps == ()


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_a_bad_travel_cost_is_rejected(library: PddlDomain, bad: float) -> None:
    with pytest.raises(ValueError, match="travel"):
        library.build_problem(state(), lambda pairs: [bad for _ in pairs])


def test_a_state_naming_what_the_scenario_does_not_is_rejected(
    library: PddlDomain, travel: Travel
) -> None:
    with pytest.raises(ValueError, match="attic"):
        library.build_problem(
            state(places={"book_1": "attic"}, goals={"book_1": "table_1"}), travel
        )


def test_steps_need_known_actions(library: PddlDomain, travel: Travel) -> None:
    with pytest.raises(ValueError, match="fly"):
        library.to_steps((PlannedAction("fly", ("here",)),), "p", travel)


def test_planning_state_is_a_value() -> None:
    facts = [on("book_1", "shelf_1"), EMPTY_HAND]
    a = PlanningState(
        HERE, tuple(facts), (on("book_1", "table_4"),), ("book_3", "book_2", "book_3")
    )
    b = PlanningState(
        HERE, tuple(reversed(facts)), (on("book_1", "table_4"),), ("book_2", "book_3")
    )
    assert a == b and repr(a) == repr(b)
    assert a.unlocated == ("book_2", "book_3")


# -- behavior specs, skills, effects, search ----------------------------------------------------


def test_behavior_specs_come_from_the_pddl_and_the_scenario(library: PddlDomain) -> None:
    specs = library.task_specs
    assert sorted(specs) == ["fetch", "goto_shelf", "goto_table", "place"]
    fetch = specs["fetch"]
    assert [str(a) for a in fetch.preconditions] == ["robot-at(?p)", "on(?b, ?p)", "hand-empty()"]
    assert [str(a) for a in fetch.effects] == [
        "not on(?b, ?p)",
        "holding(?b)",
        "not hand-empty()",
    ]
    assert fetch.observable_preconditions(("book_2", "shelf_3")) == (on("book_2", "shelf_3"),)
    assert (fetch.skill, fetch.nominal_duration_s, fetch.max_duration_s) == ("pick", 25.0, 60.0)
    goto = specs["goto_shelf"]
    assert (goto.skill, goto.travel, goto.max_duration_s) == ("navigate", ("?from", "?to"), 70.0)
    assert goto.is_navigation and not fetch.is_navigation
    assert library.navigations() == frozenset({"goto_shelf", "goto_table"})
    observations = library.observation_specs
    assert sorted(observations) == [ObservationKind.SEARCH, ObservationKind.VERIFY]
    verify = observations[ObservationKind.VERIFY]
    assert (verify.targets, verify.skill, verify.nominal_duration_s) == (("on",), "scan", 8.0)
    assert verify.max_duration_s == 15.0
    assert observations[ObservationKind.SEARCH].max_duration_s is None


def test_skill_goals_and_effects_come_from_behaviors_yaml_and_the_pddl(
    library: PddlDomain,
) -> None:
    fetch = TaskStep("p1.1", "fetch", ("book_2", "shelf_3"), target_place="shelf_3")
    place = TaskStep("p1.3", "place", ("book_2", "table_2"), target_place="table_2")
    goto = TaskStep("p1.0", "goto_shelf", ("here", "shelf_3"), target_place="shelf_3")
    assert library.skill_goal(fetch) == PickGoal("book_2", "shelf_3", 25.0)
    assert library.skill_goal(place) == PlaceGoal("table_2", "book_2", None, 12.0)
    assert library.skill_goal(goto) == NavigateGoal(place="shelf_3")
    assert library.effects(fetch) == (
        (Fact("holding", ("book_2",)),),
        (on("book_2", "shelf_3"), EMPTY_HAND),
    )
    # Where the robot is is not knowledge: its pose says that.
    assert library.effects(goto) == ((), ())


def test_search_places_come_in_tiers(library: PddlDomain) -> None:
    # The scenario's search order first, then every other place a book can lie on.
    assert library.search_places("book_2", None) == (
        ("shelf_6", "shelf_5", "shelf_4", "shelf_3", "shelf_2", "shelf_1"),
        ("table_1", "table_2", "table_3", "table_4"),
    )
    locator = library.locator_of("book_2")
    assert locator is not None and locator.fact("book_2", "shelf_1") == on("book_2", "shelf_1")
    assert library.locator_of("nobody") is None


# -- invariant: plans are executable -----------------------------------------------------------

SHELVES = ("shelf_1", "shelf_2", "shelf_3", "shelf_4", "shelf_5", "shelf_6")
TABLES = ("table_1", "table_2", "table_3", "table_4")


@st.composite
def planning_states(draw: st.DrawFn) -> PlanningState:
    books = draw(st.lists(st.sampled_from(("book_1", "book_2", "book_3")), min_size=1, unique=True))
    goals = {b: draw(st.sampled_from(TABLES)) for b in books}
    holding = draw(st.sampled_from([None, *books]))
    places = {b: draw(st.sampled_from(SHELVES)) for b in books if b != holding}
    robot_at = draw(st.sampled_from((HERE, *SHELVES, *TABLES)))
    return state(robot_at=robot_at, places=places, goals=goals, holding=holding)


@settings(max_examples=15, deadline=None)
@given(start=planning_states())
def test_every_plan_runs_and_reaches_every_goal(
    library: PddlDomain, travel: Travel, planner: FastDownwardPlanner, start: PlanningState
) -> None:
    result, steps = plan(library, start, travel, planner, "h")
    assert result.status is PlanStatus.SOLVED, result.message
    facts = set(start.facts)
    at = start.robot_at
    for step in steps:
        for fact in step.preconditions:  # what the step relies on holds when it starts
            assert fact in facts
        spec = library.task_specs[step.behavior]
        binding = spec.bind(step.args)
        for atom in spec.preconditions:  # every precondition, observable or not
            fact = atom.ground(binding)
            holds = at == fact.args[0] if atom.predicate == "robot-at" else fact in facts
            assert holds == atom.positive, f"{step}: {atom}"
        added, deleted = library.effects(step)
        facts = (facts - set(deleted)) | set(added)
        if spec.is_navigation:
            at = step.target_place or at
    assert set(start.goals) <= facts
