"""The library domain: states to problems, plans to task steps."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from unified_planning.io import PDDLWriter

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import on
from activeobs.domains.library import (
    COST_UNITS_PER_S,
    HERE,
    LibraryDomain,
    PlanningState,
    TravelCost,
)
from activeobs.planning import (
    EngineOutcome,
    FastDownwardPlanner,
    PddlFiles,
    PlannedAction,
    PlanResult,
    PlanStatus,
    TaskPlanner,
)

PAPER_GOALS = {"book_1": "table_4", "book_2": "table_2", "book_3": "table_3"}
PRIOR_PLACES = {"book_1": "shelf_1", "book_2": "shelf_2", "book_3": "shelf_3"}


class NoEngine(TaskPlanner):
    """Fails the test if a planning process would be started."""

    @property
    def name(self) -> str:
        return "no-engine"

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        raise AssertionError("the engine should not run")


def state(**kwargs: object) -> PlanningState:
    fields: dict[str, object] = {
        "robot_at": HERE,
        "holding": None,
        "book_places": PRIOR_PLACES,
        "goals": PAPER_GOALS,
    }
    fields.update(kwargs)
    return PlanningState(**fields)  # type: ignore[arg-type]


def deliveries(steps: tuple[TaskStep, ...]) -> dict[str, str]:
    return {s.args[0]: s.args[1] for s in steps if s.behavior == "place" and not s.missing}


def cost_units(travel: TravelCost, a: str, b: str) -> int:
    return round(travel(a, b) * COST_UNITS_PER_S)


# -- the paper's three deliveries --------------------------------------------------------------


def test_prior_knowledge_plans_the_three_deliveries(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    assert library.initial_state() == state()
    result, steps = library.plan(library.initial_state(), travel, planner, 30.0, "p1")
    assert result.status is PlanStatus.SOLVED
    assert len(steps) == 12
    assert deliveries(steps) == PAPER_GOALS
    assert [s.step_id for s in steps] == [f"p1.{i}" for i in range(12)]
    assert [s.behavior for s in steps] == ["goto_shelf", "fetch", "goto_table", "place"] * 3
    for goto, fetch, trip, place in (steps[i : i + 4] for i in range(0, 12, 4)):
        book, shelf = fetch.args
        assert goto.target_place == fetch.target_place == shelf == PRIOR_PLACES[book]
        assert goto.preconditions == fetch.preconditions == (on(book, shelf),)
        assert trip.target_place == place.target_place == PAPER_GOALS[book]
        assert trip.preconditions == place.preconditions == ()
        assert goto.estimate_s == travel(*goto.args)
        assert trip.estimate_s == travel(*trip.args)
        assert (fetch.estimate_s, place.estimate_s) == (25.0, 12.0)
        assert [s.max_duration_s for s in (goto, fetch, trip, place)] == [70.0, 60.0, 70.0, 30.0]
        assert all(s.missing == () for s in (goto, fetch, trip, place))
    # Consecutive trips join up: each starts where the last one ended.
    trips = [s for s in steps if s.behavior.startswith("goto")]
    assert trips[0].args[0] == HERE
    assert all(a.args[1] == b.args[0] for a, b in itertools.pairwise(trips))


def test_the_order_of_deliveries_minimizes_travel(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    result, steps = library.plan(state(), travel, planner, 30.0, "p1")

    def order_cost(order: tuple[str, ...]) -> int:
        stops = [
            HERE,
            *itertools.chain.from_iterable((PRIOR_PLACES[b], PAPER_GOALS[b]) for b in order),
        ]
        return sum(cost_units(travel, a, b) for a, b in itertools.pairwise(stops))

    best = min(order_cost(order) for order in itertools.permutations(PAPER_GOALS))
    durations = library.scenario.durations
    per_delivery = round((durations.fetch_s + durations.place_s) * COST_UNITS_PER_S)
    fetch_and_place = per_delivery * len(PAPER_GOALS)
    assert result.cost == best + fetch_and_place
    trips = sum(cost_units(travel, *s.args) for s in steps if s.behavior.startswith("goto"))
    assert trips == best


def test_holding_a_book_delivers_it_first(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    held = state(robot_at="shelf_1", holding="book_1")
    result, steps = library.plan(held, travel, planner, 30.0, "p2")
    assert result.status is PlanStatus.SOLVED
    assert len(steps) == 10
    assert (steps[0].behavior, steps[0].args) == ("goto_table", ("shelf_1", "table_4"))
    assert (steps[1].behavior, steps[1].args) == ("place", ("book_1", "table_4"))
    assert deliveries(steps) == PAPER_GOALS


def test_from_a_table_with_an_empty_hand(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    at_table = state(robot_at="table_2", goals={"book_3": "table_3"})
    _, steps = library.plan(at_table, travel, planner, 30.0, "p3")
    assert [(s.behavior, s.args) for s in steps] == [
        ("goto_shelf", ("table_2", "shelf_3")),
        ("fetch", ("book_3", "shelf_3")),
        ("goto_table", ("shelf_3", "table_3")),
        ("place", ("book_3", "table_3")),
    ]


def test_an_unlocated_book_gets_unresolved_steps(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    missing = state(book_places={"book_1": "shelf_1", "book_2": "shelf_3"}, unlocated=("book_3",))
    result, steps = library.plan(missing, travel, planner, 30.0, "p4")
    assert result.status is PlanStatus.SOLVED
    assert len(result.actions) == 8
    assert deliveries(steps) == {"book_1": "table_4", "book_2": "table_2"}
    unresolved = steps[8:]
    assert [s.step_id for s in unresolved] == ["p4.8", "p4.9", "p4.10", "p4.11"]
    assert [(s.behavior, s.args, s.target_place) for s in unresolved] == [
        ("goto_shelf", (), None),
        ("fetch", ("book_3",), None),
        ("goto_table", (), "table_3"),
        ("place", ("book_3", "table_3"), "table_3"),
    ]
    assert all(s.missing == ("book_3",) for s in unresolved)
    assert [s.estimate_s for s in unresolved] == [0.0, 25.0, 0.0, 12.0]
    assert [s.max_duration_s for s in unresolved] == [70.0, 60.0, 70.0, 30.0]
    assert all(not s.missing for s in steps[:8])


def test_nothing_located_plans_nothing_and_starts_no_engine(
    library: LibraryDomain, travel: TravelCost
) -> None:
    lost = state(book_places={}, unlocated=tuple(PAPER_GOALS))
    result, steps = library.plan(lost, travel, NoEngine(), 30.0, "p5")
    assert result.status is PlanStatus.SOLVED
    assert result.actions == ()
    assert len(steps) == 12
    assert [s.missing for s in steps] == [(b,) for b in sorted(PAPER_GOALS) for _ in range(4)]


def test_zero_goals_give_an_empty_plan(library: LibraryDomain, travel: TravelCost) -> None:
    result, steps = library.plan(state(goals={}), travel, NoEngine(), 30.0, "p6")
    assert result.status is PlanStatus.SOLVED
    assert (result.actions, steps) == ((), ())


def test_a_book_already_on_its_table_needs_no_steps(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    done = state(book_places={**PRIOR_PLACES, "book_1": "table_4"})
    _, steps = library.plan(done, travel, planner, 30.0, "p7")
    assert len(steps) == 8
    assert all("book_1" not in s.args for s in steps)


def test_same_state_same_problem_same_steps(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    texts = {PDDLWriter(library.build_problem(state(), travel)).get_problem() for _ in range(2)}
    assert len(texts) == 1
    first = library.plan(state(), travel, planner, 30.0, "p1")[1]
    second = library.plan(state(), travel, planner, 30.0, "p1")[1]
    assert first == second


def test_travel_costs_are_asked_only_for_useful_trips(
    library: LibraryDomain, travel: TravelCost
) -> None:
    asked: list[tuple[str, str]] = []

    def recording(a: str, b: str) -> float:
        asked.append((a, b))
        return travel(a, b)

    library.build_problem(state(), recording)
    shelves, tables = set(PRIOR_PLACES.values()), set(PAPER_GOALS.values())
    expected = (
        {(HERE, p) for p in shelves | tables}
        | {(s, t) for s in shelves for t in tables}
        | {(t, s) for s in shelves for t in tables}
    )
    assert sorted(asked) == asked  # deterministic order
    assert set(asked) == expected and len(asked) == len(expected)


def test_an_unreachable_shelf_leaves_its_book_unplannable(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner
) -> None:
    def blocked(a: str, b: str) -> float:
        return math.inf if "shelf_1" in (a, b) else travel(a, b)

    result, steps = library.plan(state(goals={"book_1": "table_4"}), blocked, planner, 30.0, "p8")
    assert result.status is PlanStatus.UNSOLVABLE
    assert steps == ()


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_a_bad_travel_cost_is_rejected(library: LibraryDomain, bad: float) -> None:
    with pytest.raises(ValueError, match="travel_cost_s"):
        library.build_problem(state(), lambda a, b: bad)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"robot_at": "kitchen"}, "robot_at"),
        ({"holding": "book_9"}, "held book book_9 has no delivery goal"),
        ({"goals": {"book_1": "shelf_4"}}, "not a table"),
        ({"book_places": {"book_1": "attic"}, "goals": {"book_1": "table_1"}}, "not a place"),
        ({"book_places": {}, "goals": {"book_1": "table_1"}}, "neither held, located"),
        ({"unlocated": ("book_1",)}, "both located"),
    ],
)
def test_invalid_states_are_rejected(
    library: LibraryDomain, travel: TravelCost, changes: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        library.build_problem(state(**changes), travel)


def test_entries_without_a_goal_are_ignored(library: LibraryDomain, travel: TravelCost) -> None:
    extra = state(
        goals={"book_1": "table_4"},
        book_places={**PRIOR_PLACES, "book_9": "attic"},
        unlocated=("book_8",),
    )
    problem = library.build_problem(extra, travel)
    books = {o.name for o in problem.all_objects if o.type.name == "book"}
    assert books == {"book_1"}


def test_steps_need_a_solved_plan_with_known_actions(
    library: LibraryDomain, travel: TravelCost
) -> None:
    failed = PlanResult(PlanStatus.TIMEOUT, (), 1.0, "x", "timed out")
    with pytest.raises(ValueError, match="timeout"):
        library.to_steps(failed, state(), travel, plan_id="p")
    odd = PlanResult(PlanStatus.SOLVED, (PlannedAction("fly", ("here",)),), 1.0, "x")
    with pytest.raises(ValueError, match="fly"):
        library.to_steps(odd, state(), travel, plan_id="p")


# -- the state ---------------------------------------------------------------------------------


def test_planning_state_owns_its_data() -> None:
    goals = {"book_1": "table_4"}
    places = {"book_1": "shelf_1"}
    frozen = PlanningState(HERE, None, places, goals, ("book_3", "book_2", "book_3"))
    goals["book_2"] = "table_1"
    places["book_1"] = "shelf_6"
    assert dict(frozen.goals) == {"book_1": "table_4"}
    assert dict(frozen.book_places) == {"book_1": "shelf_1"}
    assert frozen.unlocated == ("book_2", "book_3")


def test_from_beliefs_finds_the_unlocated_books() -> None:
    made = PlanningState.from_beliefs(
        goals=PAPER_GOALS,
        believed_places={"book_1": "shelf_1", "book_7": "shelf_2"},
        holding="book_2",
    )
    assert made.unlocated == ("book_3",)
    assert dict(made.book_places) == {"book_1": "shelf_1"}
    assert made.planned_books() == ("book_1", "book_2")


# -- behavior specs ----------------------------------------------------------------------------


def test_behavior_specs_come_from_the_pddl_and_the_scenario(library: LibraryDomain) -> None:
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
    assert (fetch.skill, fetch.nominal_duration_s, fetch.max_duration_s) == ("fetch", 25.0, 60.0)
    goto = specs["goto_shelf"]
    assert (goto.skill, goto.travel, goto.serves, goto.max_duration_s) == (
        "navigate",
        ("?from", "?to"),
        ("fetch",),
        70.0,
    )
    assert goto.estimate_s(("here", "shelf_1"), lambda a, b: 42.0) == 42.0
    observations = library.observation_specs
    assert sorted(observations) == [ObservationKind.SEARCH, ObservationKind.VERIFY]
    verify = observations[ObservationKind.VERIFY]
    assert (verify.target_predicate, verify.skill, verify.nominal_duration_s) == ("on", "scan", 8.0)
    assert verify.max_duration_s == 15.0
    assert observations[ObservationKind.SEARCH].max_duration_s is None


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
    return PlanningState(robot_at, holding, places, goals)


@settings(max_examples=15, deadline=None)
@given(start=planning_states())
def test_every_plan_runs_and_delivers_everything(
    library: LibraryDomain, travel: TravelCost, planner: FastDownwardPlanner, start: PlanningState
) -> None:
    result, steps = library.plan(start, travel, planner, 30.0, "h")
    assert result.status is PlanStatus.SOLVED, result.message
    at, holding, where = start.robot_at, start.holding, dict(start.book_places)
    for step in steps:
        for fact in step.preconditions:  # what the step relies on holds when it starts
            assert where.get(fact.args[0]) == fact.args[1]
        if step.behavior.startswith("goto"):
            assert step.args[0] == at
            at = step.args[1]
        elif step.behavior == "fetch":
            book, shelf = step.args
            assert (at, holding, where.pop(book)) == (shelf, None, shelf)
            holding = book
        else:
            book, table = step.args
            assert (at, holding) == (table, book)
            where[book], holding = table, None
    assert holding is None
    assert where == dict(start.goals)
