"""The library domain: deliver books from shelves to tables (Xiao, Yang and Mao 2023, section 5).

The PDDL domain and the behavior metadata are data files next to this module (`domain.pddl`,
`behaviors.yaml`). This module maps what the robot believes (a `PlanningState`) to a planning
problem, and a plan back to task steps for the task execution agent, including the steps that
cannot be planned yet because a book's place is unknown.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from types import MappingProxyType

from unified_planning.model import Object, Problem

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.specs import ObservationBehaviorSpec, TaskBehaviorSpec
from activeobs.domains.definition import DomainDefinition
from activeobs.planning.engines import TaskPlanner
from activeobs.planning.result import PlannedAction, PlanResult
from activeobs.scenario.schema import Scenario

HERE = "here"  # the robot's position when it is not at a place (the start pose, mid-path)
COST_UNITS_PER_S = 10  # PDDL action costs are integers: travel time in deciseconds

GOTO_SHELF = "goto_shelf"
GOTO_TABLE = "goto_table"
FETCH = "fetch"
PLACE = "place"

TravelCost = Callable[[str, str], float]
"""Travel time in seconds between two location names ("here" or a place); math.inf: no path."""


def library_domain_dir() -> Path:
    """The directory holding the library's domain.pddl and behaviors.yaml."""
    return Path(str(files("activeobs.domains.library")))


def _frozen(mapping: Mapping[str, str]) -> Mapping[str, str]:
    return MappingProxyType(dict(sorted(mapping.items())))


@dataclass(frozen=True)
class PlanningState:
    """What the task planner plans from.

    `goals`: book -> table, the remaining deliveries (including the held book's).
    `book_places`: the believed place of books to deliver. `unlocated`: books to deliver whose
    place nobody knows; they are left out of the planning problem and come back as unresolved
    steps. Entries of `book_places` and `unlocated` for books without a goal, and the held
    book's entry in `book_places`, are ignored: callers can pass everything they believe.
    """

    robot_at: str
    holding: str | None
    book_places: Mapping[str, str]
    goals: Mapping[str, str]
    unlocated: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        # Own sorted, read-only copies: callers may mutate what they passed in.
        object.__setattr__(self, "book_places", _frozen(self.book_places))
        object.__setattr__(self, "goals", _frozen(self.goals))
        object.__setattr__(self, "unlocated", tuple(sorted(set(self.unlocated))))

    @classmethod
    def from_beliefs(
        cls,
        *,
        goals: Mapping[str, str],
        believed_places: Mapping[str, str],
        robot_at: str = HERE,
        holding: str | None = None,
    ) -> PlanningState:
        """A state where every goal book that is neither held nor believed anywhere is
        unlocated."""
        book_places = {b: p for b, p in believed_places.items() if b in goals and b != holding}
        unlocated = tuple(b for b in goals if b not in book_places and b != holding)
        return cls(robot_at, holding, book_places, goals, unlocated)

    def planned_books(self) -> tuple[str, ...]:
        """Goal books the planner plans for: held or located."""
        return tuple(b for b in self.goals if b == self.holding or b in self.located())

    def located(self) -> Mapping[str, str]:
        """Believed places of the goal books that are not held."""
        return {b: p for b, p in self.book_places.items() if b in self.goals and b != self.holding}

    def unlocated_goals(self) -> tuple[str, ...]:
        """Goal books that are neither held nor located, sorted."""
        return tuple(b for b in self.unlocated if b in self.goals and b != self.holding)


class LibraryDomain:
    """The library domain for one scenario: behavior specs, problem building, plan to steps."""

    def __init__(self, definition: DomainDefinition, scenario: Scenario) -> None:
        self.definition = definition
        self.scenario = scenario
        self.task_specs: Mapping[str, TaskBehaviorSpec] = MappingProxyType(
            definition.task_specs(scenario)
        )
        self.observation_specs: Mapping[ObservationKind, ObservationBehaviorSpec] = (
            MappingProxyType(definition.observation_specs(scenario))
        )
        self.shelves = frozenset(scenario.shelves())
        self.tables = frozenset(scenario.tables())
        missing = {GOTO_SHELF, GOTO_TABLE, FETCH, PLACE} - set(self.task_specs)
        if missing:
            raise ValueError(f"not a library domain: no action(s) {sorted(missing)}")

    @classmethod
    def from_scenario(
        cls, scenario: Scenario, definition: DomainDefinition | None = None
    ) -> LibraryDomain:
        """The library domain shipped with activeobs (or `definition`) for `scenario`.

        Loading parses the PDDL domain (a few tenths of a second): build one per run and reuse.
        """
        return cls(definition or DomainDefinition.load(library_domain_dir()), scenario)

    def initial_state(self) -> PlanningState:
        """All the scenario's tasks, from its prior knowledge (newest prior fact per book)."""
        goals = {task.book: task.to for task in self.scenario.tasks}
        newest = sorted(self.scenario.knowledge.prior, key=lambda f: -f.age_s)
        places = {fact.book: fact.place for fact in newest}
        return PlanningState.from_beliefs(goals=goals, believed_places=places)

    # -- state -> problem ----------------------------------------------------------------------

    def build_problem(self, state: PlanningState, travel_cost_s: TravelCost) -> Problem:
        """The planning problem for `state`: deliver every located or held goal book.

        Only places the plan can use are objects, and travel costs are set only for trips an
        optimal plan can make (from the robot's position anywhere; shelf to goal table; goal
        table to shelf); PDDL leaves an action whose cost is undefined inapplicable, so this
        keeps calls to `travel_cost_s` and the search small. An infinite travel cost (no path)
        leaves the trip out in the same way.
        """
        self._check(state)
        problem = self.definition.new_problem(self.definition.name)
        types = {name: problem.user_type(name) for name in ("shelf", "table", "book")}
        books = state.planned_books()
        located = state.located()
        pickups = sorted(set(located.values()))
        drops = sorted({state.goals[b] for b in books})
        places = sorted({*pickups, *drops, *([state.robot_at] if state.robot_at != HERE else [])})
        objects: dict[str, Object] = {HERE: problem.object(HERE)}
        for name in places:
            kind = "shelf" if name in self.shelves else "table"
            objects[name] = Object(name, types[kind])
        for book in books:
            objects[book] = Object(book, types["book"])
        problem.add_objects([objects[name] for name in (*places, *books)])

        robot_at, on_fluent = problem.fluent("robot-at"), problem.fluent("on")
        problem.set_initial_value(robot_at(objects[state.robot_at]), True)
        if state.holding is None:
            problem.set_initial_value(problem.fluent("hand-empty")(), True)
        else:
            problem.set_initial_value(problem.fluent("holding")(objects[state.holding]), True)
        for book in books:
            if book in located:
                problem.set_initial_value(on_fluent(objects[book], objects[located[book]]), True)
            problem.add_goal(on_fluent(objects[book], objects[state.goals[book]]))

        for behavior in (FETCH, PLACE):
            duration_s = self.task_specs[behavior].nominal_duration_s or 0.0
            cost = problem.fluent(f"{behavior}-cost")
            problem.set_initial_value(cost(), _cost_units(behavior, "", duration_s))
        travel = problem.fluent("travel-cost")
        for origin, destination in _trips(state.robot_at, places, pickups, drops):
            cost = _cost_units(origin, destination, travel_cost_s(origin, destination))
            if cost is not None:
                problem.set_initial_value(travel(objects[origin], objects[destination]), cost)
        return problem

    def _check(self, state: PlanningState) -> None:
        furniture = self.shelves | self.tables
        problems = []
        if state.robot_at != HERE and state.robot_at not in furniture:
            problems.append(f"robot_at {state.robot_at!r} is neither {HERE!r} nor a place")
        if state.holding is not None and state.holding not in state.goals:
            problems.append(f"held book {state.holding} has no delivery goal")
        located, unlocated = state.located(), state.unlocated_goals()
        for book, table in state.goals.items():
            if table not in self.tables:
                problems.append(f"goal of {book}: {table!r} is not a table")
            if book in located and book in unlocated:
                problems.append(f"{book} is both located (on {located[book]}) and unlocated")
            elif not (book == state.holding or book in located or book in unlocated):
                problems.append(f"{book} has a goal but is neither held, located nor unlocated")
        for book, place in located.items():
            if place not in furniture:
                problems.append(f"place of {book}: {place!r} is not a place")
        if problems:
            raise ValueError("invalid planning state: " + "; ".join(problems))

    # -- plan -> steps -------------------------------------------------------------------------

    def to_steps(
        self,
        result: PlanResult,
        state: PlanningState,
        travel_cost_s: TravelCost,
        *,
        plan_id: str,
    ) -> tuple[TaskStep, ...]:
        """Task steps for a solved plan, then unresolved steps for each unlocated book.

        A trip relies on the observable preconditions of the step it is made for: goto_shelf(to)
        carries on(b, to) of the fetch that follows it. Each unlocated book (sorted by name)
        adds goto_shelf, fetch, goto_table, place with `missing=(book,)`; their unknown
        arguments are left out (goto_shelf has none, fetch has only the book), and trips with an
        unknown origin have a zero estimate.
        """
        if not result.solved:
            raise ValueError(f"no steps for a plan that is {result.status}: {result.message}")
        steps: list[TaskStep] = []
        for index, action in enumerate(result.actions):
            spec = self._spec(action.name)
            preconditions = spec.observable_preconditions(action.args)
            if spec.serves:
                preconditions += self._served(result.actions, index, spec)
            steps.append(
                TaskStep(
                    step_id=f"{plan_id}.{len(steps)}",
                    behavior=action.name,
                    args=action.args,
                    preconditions=preconditions,
                    estimate_s=spec.estimate_s(action.args, travel_cost_s),
                    max_duration_s=spec.max_duration_s,
                    target_place=spec.target_place(action.args),
                )
            )
        for book in state.unlocated_goals():
            steps.extend(self._unresolved(book, state.goals[book], plan_id, len(steps)))
        return tuple(steps)

    def _spec(self, name: str) -> TaskBehaviorSpec:
        spec = self.task_specs.get(name)
        if spec is None:
            raise ValueError(f"plan has an action {name!r} that is not in the domain")
        return spec

    def _served(
        self, actions: tuple[PlannedAction, ...], index: int, trip: TaskBehaviorSpec
    ) -> tuple[Fact, ...]:
        """Observable preconditions of the steps this trip is for, up to the next trip."""
        target = trip.target_place(actions[index].args)
        served: list[Fact] = []
        for action in actions[index + 1 :]:
            spec = self._spec(action.name)
            if spec.travel is not None:
                break
            if action.name in trip.serves and spec.target_place(action.args) == target:
                served.extend(spec.observable_preconditions(action.args))
        return tuple(served)

    def _unresolved(self, book: str, table: str, plan_id: str, first: int) -> list[TaskStep]:
        def step(
            offset: int, behavior: str, args: tuple[str, ...], estimate_s: float, target: str | None
        ) -> TaskStep:
            return TaskStep(
                step_id=f"{plan_id}.{first + offset}",
                behavior=behavior,
                args=args,
                missing=(book,),
                estimate_s=estimate_s,
                max_duration_s=self.task_specs[behavior].max_duration_s,
                target_place=target,
            )

        fetch_s = self.task_specs[FETCH].nominal_duration_s or 0.0
        place_s = self.task_specs[PLACE].nominal_duration_s or 0.0
        return [
            step(0, GOTO_SHELF, (), 0.0, None),
            step(1, FETCH, (book,), fetch_s, None),
            step(2, GOTO_TABLE, (), 0.0, table),
            step(3, PLACE, (book, table), place_s, table),
        ]

    # -- both ----------------------------------------------------------------------------------

    def plan(
        self,
        state: PlanningState,
        travel_cost_s: TravelCost,
        planner: TaskPlanner,
        timeout_s: float,
        plan_id: str,
    ) -> tuple[PlanResult, tuple[TaskStep, ...]]:
        """Build, solve and convert. Steps are empty unless the result is SOLVED."""
        problem = self.build_problem(state, travel_cost_s)
        result = planner.solve(problem, timeout_s)
        if not result.solved:
            return result, ()
        return result, self.to_steps(result, state, travel_cost_s, plan_id=plan_id)


def _trips(
    robot_at: str, places: Iterable[str], pickups: Iterable[str], drops: Iterable[str]
) -> list[tuple[str, str]]:
    """The (origin, destination) pairs an optimal delivery plan can travel, sorted."""
    drops = list(drops)
    trips = {(robot_at, p) for p in places}
    for shelf in pickups:
        trips.update((shelf, table) for table in drops)
        trips.update((table, shelf) for table in drops)
    return sorted((a, b) for a, b in trips if a != b)


def _cost_units(origin: str, destination: str, cost_s: float) -> int | None:
    if cost_s == math.inf:
        return None
    if not (math.isfinite(cost_s) and cost_s >= 0.0):
        raise ValueError(f"travel_cost_s({origin}, {destination}) = {cost_s}; need >= 0 or inf")
    return round(cost_s * COST_UNITS_PER_S)


__all__ = [
    "COST_UNITS_PER_S",
    "HERE",
    "LibraryDomain",
    "PlanningState",
    "TravelCost",
    "library_domain_dir",
]
