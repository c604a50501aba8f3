"""`PddlDomain`: the `Domain` interface from a PDDL domain, a behaviors.yaml and a scenario.

Planning works in two phases. The first plans the goals whose objects are located: the
problem's objects are the objects and places the goals and believed facts mention, its initial
state the believed facts, and travel costs are set for the trips a plan can make (`trips`, a
hook). The second, only when some goal objects are unlocated, continues from where the first
plan leaves the robot, with each unlocated object assumed at a stand-in place that has the
type and the travel costs of the first place a search would look at; its steps are marked as
missing those objects. So the steps for what must still be found come last, with realistic
estimates, and the observation decision sees every step that needs a search.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING

from unified_planning.model import Object, Problem

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain, PlanningState, PlanOutcome, Travel
from activeobs.domain.specs import Observable, ObservationBehaviorSpec, TaskBehaviorSpec
from activeobs.domains.definition import DomainDefinition
from activeobs.planning.result import PlannedAction, PlanResult, PlanStatus
from activeobs.robot.skills import NavigateGoal, PickGoal, PlaceGoal, SkillGoal
from activeobs.scenario.schema import Scenario

# The planners are imported when a plan is made: a process that only reads the domain (the
# knowledge agent's) does not load them.
if TYPE_CHECKING:
    from activeobs.domains.routed import DeliveryRoutes
    from activeobs.planning.cache import PlanMemo
    from activeobs.planning.engines import TaskPlanner

STAND_IN_PREFIX = "unknown-of-"  # a stand-in place for an unlocated object (not a valid name)


class PddlDomain(Domain):
    """A domain from its definition and one scenario (objects, places, durations, limits)."""

    def __init__(self, definition: DomainDefinition, scenario: Scenario) -> None:
        self.definition = definition
        self.scenario = scenario
        self.name = definition.name
        self._task_specs: Mapping[str, TaskBehaviorSpec] = MappingProxyType(
            definition.task_specs(scenario.durations_s, scenario.limits_s)
        )
        self._observation_specs: Mapping[ObservationKind, ObservationBehaviorSpec] = (
            MappingProxyType(definition.observation_specs(scenario.durations_s, scenario.limits_s))
        )
        self.object_types: Mapping[str, str] = MappingProxyType(
            {o.name: o.type for o in scenario.objects}
        )
        self.place_types: Mapping[str, str] = MappingProxyType(
            {p.name: p.type for p in scenario.world.places}
        )
        self.regions: Mapping[str, str | None] = MappingProxyType(
            {p.name: p.region for p in scenario.world.places}
        )
        self._goal_objects: dict[Fact, tuple[str, ...]] = {}
        behaviors = definition.behaviors
        self._here = behaviors.robot.here
        self._robot_at = behaviors.robot.at
        self._travel_function = behaviors.costs.travel
        self._units_per_s = behaviors.costs.units_per_s

    @cached_property
    def _routes(self) -> DeliveryRoutes | None:
        """The routing view, if behaviors.yaml declares deliveries (`routing`)."""
        if self.definition.behaviors.routing is None:
            return None
        from activeobs.domains.routed import DeliveryRoutes

        return DeliveryRoutes(self)

    # -- what the domain is ---------------------------------------------------------------------

    @property
    def task_specs(self) -> Mapping[str, TaskBehaviorSpec]:
        return self._task_specs

    @property
    def observation_specs(self) -> Mapping[ObservationKind, ObservationBehaviorSpec]:
        return self._observation_specs

    @property
    def observables(self) -> Mapping[str, Observable]:
        return self.definition.observables

    @property
    def here(self) -> str:
        return self._here

    @cached_property
    def _locators(self) -> Mapping[str, Observable]:
        """Object type -> the observable that locates objects of it (first match in the file)."""
        found: dict[str, Observable] = {}
        for type_name in set(self.object_types.values()):
            for observable in self.observables.values():
                if self.definition.is_a(type_name, observable.object_type):
                    found[type_name] = observable
                    break
        return MappingProxyType(found)

    def locator_of(self, obj: str) -> Observable | None:
        type_name = self.object_types.get(obj)
        return None if type_name is None else self._locators.get(type_name)

    def place_type(self, place: str) -> str | None:
        return self.place_types.get(place)

    def initial_robot_facts(self) -> tuple[Fact, ...]:
        return self.definition.initial_robot_facts()

    def goal_objects(self, goal: Fact) -> tuple[str, ...]:
        # Asked on every idle round while a plan is held: a run has only a few goals.
        found = self._goal_objects.get(goal)
        if found is None:
            found = self._goal_objects[goal] = tuple(a for a in goal.args if a in self.object_types)
        return found

    def candidate_places(self, obj: str) -> tuple[str, ...]:
        """Every place that can hold `obj`, by the types of its locating predicate."""
        locator = self.locator_of(obj)
        if locator is None:
            return ()
        return tuple(
            name
            for name, type_name in self.place_types.items()
            if self.definition.is_a(type_name, locator.place_type)
        )

    def search_places(self, obj: str, last_known: str | None) -> tuple[tuple[str, ...], ...]:
        candidates = self.candidate_places(obj)
        preferred = [p for p in self.scenario.search_order if p in candidates]
        region = self.regions.get(last_known) if last_known is not None else None
        if not preferred and region is not None:
            # The region where it was last believed first: a patient who left their room is
            # most likely elsewhere on the same ward.
            preferred = [p for p in candidates if self.regions.get(p) == region]
        rest = [p for p in candidates if p not in preferred]
        return tuple(tier for tier in (tuple(preferred), tuple(rest)) if tier)

    def effects(self, step: TaskStep) -> tuple[tuple[Fact, ...], tuple[Fact, ...]]:
        """The step's PDDL effects, but where the robot is: its pose says that."""
        added, deleted = super().effects(step)
        return (
            tuple(f for f in added if f.predicate != self._robot_at),
            tuple(f for f in deleted if f.predicate != self._robot_at),
        )

    def robot_location_predicate(self) -> str:
        return self._robot_at

    def skill_goal(self, step: TaskStep) -> SkillGoal:
        spec = self._task_specs[step.behavior]
        if spec.is_navigation:
            return NavigateGoal(place=step.target_place)
        args = spec.skill_arguments(step.args)
        nominal_s = spec.nominal_duration_s or 0.0
        if spec.skill == "pick":
            return PickGoal(args["object"], args["place"], nominal_s)
        if spec.skill == "place":
            return PlaceGoal(args["place"], args["object"], args.get("recipient"), nominal_s)
        raise ValueError(f"{step.behavior}: no skill goal for skill {spec.skill!r}")

    def initial_state(self) -> PlanningState:
        """All the scenario's tasks, from the robot's own facts and the prior knowledge (the
        newest prior fact per object): what a run plans first, before any observation."""
        facts = set(self.initial_robot_facts())
        goals = tuple(Fact.parse(t) for t in self.scenario.tasks)
        known: dict[str, Fact] = {}
        for prior in sorted(self.scenario.knowledge.prior, key=lambda p: -p.age_s):
            fact = Fact.parse(prior.fact)
            known[self.observables[fact.predicate].object_of(fact)] = fact
        unlocated = []
        for obj in dict.fromkeys(o for g in goals for o in self.goal_objects(g)):
            if self.locator_of(obj) is None:
                continue
            if obj in known:
                facts.add(known[obj])
            else:
                unlocated.append(obj)
        return PlanningState(self.here, tuple(facts), goals, tuple(unlocated))

    # -- hooks ----------------------------------------------------------------------------------

    def trips(
        self, state: PlanningState, places: Sequence[str], goals: Sequence[Fact]
    ) -> list[tuple[str, str]]:
        """The (origin, destination) pairs a plan may travel, sorted: by default from where
        the robot is to every place, and between every two places. A domain that knows better
        (a delivery never goes from one pickup to another) returns fewer: PDDL leaves a trip
        whose cost is undefined out of the plan, and each trip is a path query."""
        start = [(state.robot_at, p) for p in places if p != state.robot_at]
        between = [(a, b) for a in places for b in places if a != b]
        return sorted(set(start + between))

    # -- planning -------------------------------------------------------------------------------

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
        unlocated = set(state.unlocated)
        later = tuple(g for g in state.goals if unlocated & set(self.goal_objects(g)))
        first = PlanningState(
            state.robot_at,
            state.facts,
            tuple(g for g in state.goals if g not in later),
        )
        result = self._solve(first, {}, travel, planner, timeout_s, memo)
        if not result.solved:
            return PlanOutcome(result, ())
        steps = self.to_steps(result.actions, plan_id, travel, first=0)
        if not later:
            return PlanOutcome(result, steps)
        second, stand_ins = self._projected(first, result.actions, later, state.unlocated)
        remaining = max(0.1, timeout_s - result.planning_time_s)
        rest = self._solve(second, stand_ins, travel, planner, remaining, memo)
        more: Sequence[TaskStep]
        if rest.solved:
            more = self.to_steps(
                rest.actions, plan_id, travel, first=len(steps), stand_ins=stand_ins
            )
        else:
            more = self._placeholders(state.unlocated, plan_id, first=len(steps))
        return PlanOutcome(result, (*steps, *more))

    def _solve(
        self,
        state: PlanningState,
        stand_ins: Mapping[str, str],
        travel: Travel,
        planner: TaskPlanner,
        timeout_s: float,
        memo: PlanMemo | None,
    ) -> PlanResult:
        if not state.goals:
            return PlanResult(PlanStatus.SOLVED, (), 0.0, planner.name, "no goals", cost=0)
        from activeobs.planning.routing import DeliveryRouter

        if isinstance(planner, DeliveryRouter):
            routed = (
                self._routes.plan(
                    state, travel, planner, timeout_s=timeout_s, stand_ins=dict(stand_ins)
                )
                if self._routes is not None
                else None
            )
            if routed is not None:
                return routed
            planner = planner.fallback  # a state the router cannot express
        places, objects = self._names(state, stand_ins)
        costs = self._travel_costs(state, places, travel, stand_ins)

        def solve() -> PlanResult:
            problem = self._problem(state, places, objects, costs, stand_ins)
            return planner.solve(problem, timeout_s)

        if memo is None:
            return solve()
        # The key is known before the problem is built: a hit builds nothing.
        key = (self.name, repr(state), tuple(sorted(stand_ins.items())), costs)
        return memo.solve(key, solve)

    def build_problem(
        self,
        state: PlanningState,
        travel: Travel,
        stand_ins: Mapping[str, str] | None = None,
    ) -> tuple[Problem, tuple[tuple[str, str, int | None], ...]]:
        """The planning problem for `state`, and the travel costs it uses (for a memo key).

        `stand_ins` maps stand-in place names to the real places whose type and costs they
        take."""
        stand_ins = stand_ins or {}
        places, objects = self._names(state, stand_ins)
        costs = self._travel_costs(state, places, travel, stand_ins)
        return self._problem(state, places, objects, costs, stand_ins), costs

    @cached_property
    def _constants(self) -> frozenset[str]:
        return frozenset(o.name for o in self.definition.template.all_objects)

    def _names(
        self, state: PlanningState, stand_ins: Mapping[str, str]
    ) -> tuple[list[str], list[str]]:
        """The places and objects `state` names besides the domain's constants, sorted."""
        constants = self._constants
        mentioned = [a for f in (*state.facts, *state.goals) for a in f.args if a not in constants]
        places = sorted(
            {a for a in mentioned if a in self.place_types or a in stand_ins}
            | ({state.robot_at} - constants)
        )
        objects = sorted({a for a in mentioned if a in self.object_types})
        unknown = sorted(set(mentioned) - set(places) - set(objects))
        if unknown:
            raise ValueError(f"planning state names what the scenario does not: {unknown}")
        return places, objects

    def _travel_costs(
        self,
        state: PlanningState,
        places: Sequence[str],
        travel: Travel,
        stand_ins: Mapping[str, str],
    ) -> tuple[tuple[str, str, int | None], ...]:
        """(origin, destination, cost units or None: no trip) for each trip a plan may make."""
        if not self.definition.has_action_costs:
            return ()  # a plan that pays for nothing needs no travel times
        pairs = self.trips(state, [p for p in places if p != self._here], state.goals)
        real = [(stand_ins.get(a, a), stand_ins.get(b, b)) for a, b in pairs]
        asked = sorted({(a, b) for a, b in real if a != b})
        times = dict(zip(asked, travel(asked), strict=True)) if asked else {}
        costs: list[tuple[str, str, int | None]] = []
        for (origin, destination), (a, b) in zip(pairs, real, strict=True):
            seconds = 0.0 if a == b else times[(a, b)]
            units = _cost_units(f"travel {origin} -> {destination}", seconds, self._units_per_s)
            costs.append((origin, destination, units))
        return tuple(costs)

    def _problem(
        self,
        state: PlanningState,
        places: Sequence[str],
        objects: Sequence[str],
        costs: Sequence[tuple[str, str, int | None]],
        stand_ins: Mapping[str, str],
    ) -> Problem:
        problem = self.definition.new_problem(self.name)
        typed: dict[str, Object] = {o.name: o for o in problem.all_objects}
        for name in places:
            type_name = self.place_types[stand_ins.get(name, name)]
            typed[name] = Object(name, problem.user_type(type_name))
        for name in objects:
            typed[name] = Object(name, problem.user_type(self.object_types[name]))
        problem.add_objects([typed[n] for n in (*places, *objects)])

        problem.set_initial_value(problem.fluent(self._robot_at)(typed[state.robot_at]), True)
        for fact in state.facts:
            fluent = problem.fluent(fact.predicate)
            problem.set_initial_value(fluent(*(typed[a] for a in fact.args)), True)
        for goal in state.goals:
            problem.add_goal(problem.fluent(goal.predicate)(*(typed[a] for a in goal.args)))
        for spec in self._task_specs.values():
            if spec.cost_function is not None:
                units = _cost_units(spec.name, spec.nominal_duration_s or 0.0, self._units_per_s)
                problem.set_initial_value(problem.fluent(spec.cost_function)(), units)
        if costs:
            cost_fluent = problem.fluent(self._travel_function)
            for origin, destination, units in costs:
                if units is not None:
                    problem.set_initial_value(cost_fluent(typed[origin], typed[destination]), units)
        return problem

    def to_steps(
        self,
        actions: Sequence[PlannedAction],
        plan_id: str,
        travel: Travel,
        *,
        first: int = 0,
        stand_ins: Mapping[str, str] | None = None,
    ) -> tuple[TaskStep, ...]:
        """Task steps for planned actions. A trip relies on the observable preconditions of
        the steps it is made for (those at its target, up to the next trip), unless an earlier
        step of the plan makes them true. Stand-in places show as '?', and their steps are
        missing the objects they stand in for."""
        stand_ins = stand_ins or {}
        missing_of = {s: s.removeprefix(STAND_IN_PREFIX) for s in stand_ins}
        steps: list[TaskStep] = []
        established: set[Fact] = set()  # what earlier steps of this plan make true
        for index, action in enumerate(actions):
            spec = self._spec(action.name)
            preconditions = spec.observable_preconditions(action.args)
            if spec.is_navigation:
                preconditions += self._served(actions, index, spec)
            # The robot relies on knowledge only for what its own plan does not establish.
            preconditions = tuple(f for f in preconditions if f not in established)
            added, deleted = spec.ground_effects(action.args)
            established = (established - set(deleted)) | set(added)
            missing = tuple(dict.fromkeys(missing_of[a] for a in action.args if a in missing_of))
            target = spec.target_place(action.args)
            real_args = tuple(stand_ins.get(a, a) for a in action.args)
            steps.append(
                TaskStep(
                    step_id=f"{plan_id}.{first + len(steps)}",
                    behavior=action.name,
                    args=tuple("?" if a in stand_ins else a for a in action.args),
                    preconditions=tuple(
                        f for f in preconditions if not set(f.args) & set(stand_ins)
                    ),
                    missing=missing,
                    estimate_s=spec.estimate_s(real_args, lambda a, b: _one(travel, a, b)),
                    max_duration_s=spec.max_duration_s,
                    target_place=None if target in stand_ins else target,
                )
            )
        return tuple(steps)

    # -- internals ------------------------------------------------------------------------------

    def _spec(self, name: str) -> TaskBehaviorSpec:
        spec = self._task_specs.get(name)
        if spec is None:
            raise ValueError(f"plan has an action {name!r} that is not in the domain")
        return spec

    def _served(
        self, actions: Sequence[PlannedAction], index: int, trip: TaskBehaviorSpec
    ) -> tuple[Fact, ...]:
        target = trip.target_place(actions[index].args)
        served: list[Fact] = []
        for action in actions[index + 1 :]:
            spec = self._spec(action.name)
            if spec.is_navigation:
                break
            if spec.target_place(action.args) == target:
                served.extend(spec.observable_preconditions(action.args))
        return tuple(served)

    def _projected(
        self,
        state: PlanningState,
        actions: Sequence[PlannedAction],
        goals: tuple[Fact, ...],
        unlocated: tuple[str, ...],
    ) -> tuple[PlanningState, dict[str, str]]:
        """Where the first plan leaves the robot, with each unlocated object at a stand-in for
        the first place a search would look at."""
        facts = set(state.facts)
        robot_at = state.robot_at
        for action in actions:
            spec = self._spec(action.name)
            added, deleted = spec.ground_effects(action.args)
            facts -= set(deleted)
            facts |= set(added)
            if spec.is_navigation:
                robot_at = spec.target_place(action.args)
        facts = {f for f in facts if f.predicate != self._robot_at}
        stand_ins: dict[str, str] = {}
        for obj in unlocated:
            locator = self.locator_of(obj)
            tiers = self.search_places(obj, None)
            if locator is None or not tiers:
                continue
            stand_in = f"{STAND_IN_PREFIX}{obj}"
            stand_ins[stand_in] = tiers[0][0]
            facts.add(locator.fact(obj, stand_in))
        return PlanningState(robot_at, tuple(facts), goals), stand_ins

    def _placeholders(self, objects: Sequence[str], plan_id: str, first: int) -> list[TaskStep]:
        """When no plan reaches an unlocated object even at a stand-in place: one waiting step
        each, so that its search is still decided and the robot still waits for it."""
        navigation = sorted(self.navigations())[0]
        return [
            TaskStep(f"{plan_id}.{first + k}", navigation, (), missing=(obj,))
            for k, obj in enumerate(objects)
        ]


def _one(travel: Travel, origin: str, destination: str) -> float:
    return 0.0 if origin == destination else float(travel([(origin, destination)])[0])


def _cost_units(what: str, seconds: float, units_per_s: int) -> int | None:
    """A duration as the integer action cost PDDL needs; None for no path."""
    if seconds == math.inf:
        return None
    if not (math.isfinite(seconds) and seconds >= 0.0):
        raise ValueError(f"{what}: cost {seconds} s; need >= 0 or inf")
    return round(seconds * units_per_s)
