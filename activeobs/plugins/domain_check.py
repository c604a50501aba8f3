"""`check_domain`: a domain's behavior specs agree with its PDDL, and it plans a scenario.

The specs checked are the ones the agents use, `domain.task_specs`, `domain.observables` and
`domain.observation_specs`, so a plugin subclass that builds its own is checked as well as one
read from behaviors.yaml. The PDDL is the definition's parsed domain. The checks, each a line of
the `ContractError` when it fails:

- every task behavior is a PDDL action of the same name, with the action's parameters (names
  and types), preconditions and effects; every PDDL action has a task behavior;
- its target, skill arguments and travel parameters are parameters of the action; its target is
  of a location type (the robot goes there), and a non-navigation requires the robot there;
- a navigation travels between two parameters, the second being its target, moves the robot
  there (an effect `robot-at(target)`) and, with action costs, pays the travel function of those
  two parameters; any other behavior has a nominal duration;
- cost functions exist (without parameters) and are the ones the PDDL actions pay;
- observables are PDDL predicates whose first parameter is the object, with the predicate's
  types, and a place of a location type; search and verify both exist and target observables;
- the robot's location predicate, its `here` constant and its initial facts are the PDDL's;
- the scenario's durations and limits are keyed by the domain's behaviors, its object and place
  types are PDDL types, its tasks are PDDL atoms over its names, and every located goal object
  has places to search;
- the domain plans the scenario's initial state (`initial_state()`): the planner solves it, the
  steps' preconditions hold in turn from the initial facts and their effects make every goal
  true, each step for an unlocated object says it is missing, and every other step has a skill
  goal (`skill_goal`) of its skill's kind, naming places and objects of the scenario.

The static checks run first; planning runs only when they pass, since a plan of a domain whose
specs disagree with its PDDL explains nothing.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from activeobs.core.errors import ActiveObsError, ContractError, ContractProblem
from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain, PlanningState, Travel
from activeobs.domain.specs import AtomTemplate, Parameter, TaskBehaviorSpec
from activeobs.domains.definition import SKILLS, DomainDefinition, DomainError
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import domain_class, domain_folder
from activeobs.planning.engines import (
    PlannerUnavailableError,
    TaskPlanner,
    make_planner,
    planner_names,
)
from activeobs.plugins.report import Report
from activeobs.robot.skills import NavigateGoal, PickGoal, PlaceGoal, SkillGoal
from activeobs.scenario.schema import Scenario

PLAN_ID = "contract"
WILDCARD = "?"  # how a step shows a stand-in place (an unlocated object's)
_GOAL_KIND: Mapping[str, type] = {"navigate": NavigateGoal, "pick": PickGoal, "place": PlaceGoal}


def check_domain(
    domain: Domain | str | Path,
    scenario: Scenario,
    *,
    planner: TaskPlanner | None = None,
    travel: Travel | None = None,
    timeout_s: float = 30.0,
) -> None:
    """Check that `domain` keeps the domain contract for `scenario`; raise `ContractError`
    listing every broken item, warn (`ContractWarning`) for what is legal but suspicious.

    `domain`: a `PddlDomain` built for `scenario`, a registered domain's name or a domain
    folder (built for `scenario` as a run would build it). `planner`: the engine to plan with
    (default: Fast Downward, else the first installed; with none, the planning checks are
    skipped with a warning). `travel`: travel times between places (default: straight lines at
    the robot's speed)."""
    label, built = _build(domain, scenario)
    report = Report(label)
    _check_static(built, scenario, report)
    report.raise_if_any()
    if planner is None:
        planner = _default_planner()
        if planner is None:
            report.warn("plan", "no planner is installed: the planning checks were skipped")
            return
    _check_plan(
        built, scenario, planner, travel or straight_line_travel(built, scenario), report, timeout_s
    )
    report.raise_if_any()


# -- building ---------------------------------------------------------------------------------


def _build(domain: Domain | str | Path, scenario: Scenario) -> tuple[str, PddlDomain]:
    if isinstance(domain, PddlDomain):
        label = f"domain {domain.name!r}"
        if domain.scenario != scenario:
            problem = ContractProblem(
                "scenario",
                f"expected the scenario the domain was built for ({domain.scenario.name!r}), "
                f"got {scenario.name!r}",
            )
            raise ContractError(label, [problem])
        return label, domain
    if isinstance(domain, Domain):
        label = f"domain {getattr(domain, 'name', type(domain).__name__)!r}"
        raise ContractError(
            label,
            [
                ContractProblem(
                    "domain",
                    f"expected a PddlDomain (built from domain.pddl and behaviors.yaml), got "
                    f"{type(domain).__name__}: the checks compare its specs with its PDDL",
                )
            ],
        )
    spec = str(domain)
    label = f"domain {spec!r}"
    try:
        definition = DomainDefinition.load(domain_folder(spec))
    except DomainError as exc:
        raise ContractError(label, [_problem_of(line, exc.path) for line in exc.problems]) from None
    except ActiveObsError as exc:
        raise ContractError(label, [ContractProblem("domain", str(exc))]) from None
    try:
        cls = domain_class(definition)
    except ActiveObsError as exc:
        raise ContractError(label, [ContractProblem("plugin", str(exc))]) from None
    try:
        return label, cls(definition, scenario)
    except Exception as exc:  # a plugin's constructor: whatever it raises is the finding
        problem = ContractProblem(
            cls.__name__,
            f"expected it to build for scenario {scenario.name!r}; it raised "
            f"{type(exc).__name__}: {exc}",
        )
        raise ContractError(label, [problem]) from None


def _problem_of(line: str, path: Path) -> ContractProblem:
    """A loader's problem line (`file[:line]: item: what is wrong`) as a contract problem."""
    line = re.sub(rf"^{re.escape(str(path))}(:\d+)?: ", "", line)
    item, sep, what = line.partition(": ")
    if not sep or " " in item:
        return ContractProblem(path.name, line)
    return ContractProblem(item, what)


def _default_planner() -> TaskPlanner | None:
    for name in dict.fromkeys(("fast-downward", *planner_names())):
        try:
            return make_planner(name)
        except PlannerUnavailableError:
            continue
    return None


def straight_line_travel(domain: Domain, scenario: Scenario) -> Travel:
    """Travel times along straight lines between place centres (the robot's start for the
    domain's `here`), at the robot's speed: a lower bound that needs no path planner."""
    centres = {p.name: p.center for p in scenario.world.places}
    centres[domain.here] = (scenario.robot.start.x_m, scenario.robot.start.y_m)
    speed_mps = scenario.robot.linear_speed_mps

    def travel(pairs: Sequence[tuple[str, str]]) -> list[float]:
        return [math.dist(centres[a], centres[b]) / speed_mps for a, b in pairs]

    return travel


# -- what the PDDL says, once ------------------------------------------------------------------


class _Pddl:
    """The parts of a definition's PDDL the checks compare with."""

    def __init__(self, definition: DomainDefinition, scenario: Scenario) -> None:
        from unified_planning.model.metrics import MinimizeActionCosts

        self.definition = definition
        template = definition.template
        self.actions = {a.name: a for a in template.actions}
        self.predicates = definition.predicates
        self.functions = {
            f.name: len(f.signature) for f in template.fluents if not f.type.is_bool_type()
        }
        self.constants = {o.name: o.type.name for o in template.all_objects}
        self.types = set(definition.type_parents)
        robot = definition.behaviors.robot
        self.robot_at = robot.at
        at = self.predicates.get(robot.at)
        self.location = at[0].type if at is not None and len(at) == 1 else None
        # The specs as the definition reads them from the PDDL: the reference a plugin's own
        # specs must agree with.
        self.reference = definition.task_specs(scenario.durations_s, scenario.limits_s)
        self.costs: dict[str, Any] = {}  # unified_planning's FNode: the action's cost
        self.has_costs = definition.has_action_costs
        for metric in template.quality_metrics:
            if isinstance(metric, MinimizeActionCosts):
                for action in template.actions:
                    self.costs[action.name] = metric.get_action_cost(action)
        self.travel_function = definition.behaviors.costs.travel

    def is_location(self, type_name: str) -> bool:
        return self.location is not None and self.definition.is_a(type_name, self.location)

    def cost_call(self, action: str) -> tuple[str, tuple[str, ...]] | None:
        """What the action adds to the metric, as (function, its arguments), when it is one
        function call; None when it pays a constant (nothing, by default)."""
        cost = self.costs.get(action)
        if cost is None or not cost.is_fluent_exp():
            return None
        args = tuple(
            f"?{a.parameter().name}" if a.is_parameter_exp() else str(a) for a in cost.args
        )
        return cost.fluent().name, args


def _params(params: Sequence[Parameter]) -> str:
    return " ".join(f"{p.name} - {p.type}" for p in params) or "none"


def _atoms(atoms: Sequence[AtomTemplate]) -> str:
    return ", ".join(str(a) for a in atoms) or "none"


# -- static checks ----------------------------------------------------------------------------


def _check_static(domain: PddlDomain, scenario: Scenario, report: Report) -> None:
    with report.guard("specs", "reading its specs and its PDDL"):
        pddl = _Pddl(domain.definition, scenario)
        _check_robot(domain, pddl, report)
        _check_task_behaviors(domain, pddl, report)
        _check_observables(domain, pddl, report)
        _check_scenario_fit(domain, pddl, scenario, report)


def _check_robot(domain: PddlDomain, pddl: _Pddl, report: Report) -> None:
    if pddl.location is None:
        report.problem(
            "robot.at",
            f"expected a PDDL predicate ({pddl.robot_at} ?l) with one parameter: where the "
            "robot is",
        )
        return
    here_type = pddl.constants.get(domain.here)
    if here_type is None:
        report.problem(
            "robot.here", f"expected a PDDL constant {domain.here}: the robot off places"
        )
    elif not pddl.is_location(here_type):
        report.problem(
            "robot.here",
            f"expected a constant of a location type, {pddl.location}; it is a {here_type}",
        )
    for fact in domain.initial_robot_facts():
        params = pddl.predicates.get(fact.predicate)
        if params is None or len(params) != len(fact.args):
            report.problem(
                "robot.initial",
                f"expected {fact} to be an atom of a PDDL predicate with "
                f"{len(fact.args)} argument(s)",
            )


def _check_task_behaviors(domain: PddlDomain, pddl: _Pddl, report: Report) -> None:
    specs = domain.task_specs
    for name in pddl.actions:
        if name not in specs:
            report.problem(
                f"task_behaviors.{name}",
                f"expected a task behavior for the PDDL action {name}: a plan may use it",
            )
    for name, spec in specs.items():
        item = f"task_behaviors.{name}"
        if spec.name != name:
            report.problem(item, f"expected a spec named {name}, got {spec.name}")
        if name not in pddl.actions:
            report.problem(
                item,
                f"expected a PDDL action {name}; the domain's actions: "
                f"{', '.join(pddl.actions) or 'none'}",
            )
            continue
        if not _check_against_action(item, spec, pddl, report):
            continue  # what its parameters name means nothing with the wrong parameters
        names = {p.name: p.type for p in spec.parameters}
        for role, param in (
            ("target", spec.target),
            *((f"args.{k}", v) for k, v in spec.skill_args),
            *((f"travel[{i}]", v) for i, v in enumerate(spec.travel or ())),
        ):
            if param not in names:
                report.problem(
                    f"{item}.{role}",
                    f"expected a parameter of {name} ({', '.join(names) or 'none'}), got {param}",
                )
        _check_skill(item, spec, report)
        target_type = names.get(spec.target)
        if target_type is not None and not pddl.is_location(target_type):
            report.problem(
                f"{item}.target",
                f"expected a parameter of a location type ({pddl.location} or a subtype): the "
                f"robot goes there; {spec.target} is a {target_type}",
            )
        if spec.is_navigation:
            _check_navigation(item, spec, names, domain, pddl, report)
        else:
            _check_at_place(item, spec, spec.target in names, pddl, report)
        if spec.max_duration_s is not None and not spec.max_duration_s > 0.0:
            report.problem(
                f"{item}.limit_s", f"expected a positive limit or none, got {spec.max_duration_s}"
            )


def _check_against_action(item: str, spec: TaskBehaviorSpec, pddl: _Pddl, report: Report) -> bool:
    """Whether its parameters are the PDDL action's (its preconditions and effects are
    reported here)."""
    reference = pddl.reference[spec.name]
    same_parameters = spec.parameters == reference.parameters
    if not same_parameters:
        report.problem(
            f"{item}.parameters",
            f"expected the PDDL action's parameters ({_params(reference.parameters)}), got "
            f"({_params(spec.parameters)})",
        )
    for what in ("preconditions", "effects"):
        ours, theirs = getattr(spec, what), getattr(reference, what)
        if set(ours) != set(theirs):
            report.problem(
                f"{item}.{what}",
                f"expected the PDDL action's {what} ({_atoms(theirs)}), got ({_atoms(ours)})",
            )
    if set(spec.observable) != set(reference.observable):
        report.problem(
            f"{item}.observable",
            f"expected the observable predicates among its preconditions "
            f"({', '.join(reference.observable) or 'none'}), got "
            f"({', '.join(spec.observable) or 'none'})",
        )
    return same_parameters


def _check_skill(item: str, spec: TaskBehaviorSpec, report: Report) -> None:
    skill = SKILLS.get(spec.skill)
    if skill is None or spec.skill == "scan":
        known = ", ".join(s for s in SKILLS if s != "scan")
        report.problem(f"{item}.skill", f"expected one of {known}, got {spec.skill!r}")
        return
    required, optional = skill
    given = {k for k, _ in spec.skill_args}
    for arg in required:
        if arg not in given:
            report.problem(f"{item}.args", f"expected an argument {arg}: {spec.skill} needs it")
    for arg in sorted(given - {*required, *optional}):
        report.problem(f"{item}.args.{arg}", f"expected no argument {arg}: {spec.skill} takes none")


def _check_navigation(
    item: str,
    spec: TaskBehaviorSpec,
    names: Mapping[str, str],
    domain: PddlDomain,
    pddl: _Pddl,
    report: Report,
) -> None:
    if spec.travel is None:
        report.problem(
            f"{item}.travel",
            "expected the two parameters it travels between: a navigation takes a trip's time",
        )
        return
    origin, destination = spec.travel
    if destination != spec.target:
        report.problem(
            f"{item}.travel",
            f"expected its destination {destination} to be its target {spec.target}",
        )
    origin_type = names.get(origin)
    here_type = pddl.constants.get(domain.here)
    if (
        origin_type is not None
        and here_type is not None
        and not pddl.definition.is_a(here_type, origin_type)
    ):
        report.warn(
            f"{item}.travel",
            f"its origin {origin} is a {origin_type}, which the robot's start "
            f"({domain.here}, a {here_type}) is not: it cannot start a run",
        )
    moves = AtomTemplate(pddl.robot_at, (destination,), True)
    if moves not in spec.effects:
        report.problem(
            f"{item}.effects",
            f"expected the effect {moves}: a navigation moves the robot to its destination",
        )
    leaves = AtomTemplate(pddl.robot_at, (origin,), False)
    if leaves not in spec.effects:
        report.warn(f"{item}.effects", f"no effect {leaves}: the plan puts the robot at two places")
    if not pddl.has_costs:
        return
    call = pddl.cost_call(spec.name)
    if call is None:
        report.warn(
            f"{item}.cost",
            "the PDDL action pays nothing: plans ignore travel times, so they are not the fastest",
        )
    elif call != (pddl.travel_function, spec.travel):
        report.problem(
            f"{item}.cost",
            f"expected the PDDL action to pay ({pddl.travel_function} {origin} {destination}), "
            f"the trip's time the problem sets; it pays ({' '.join((call[0], *call[1]))})",
        )
    if pddl.functions.get(pddl.travel_function) != 2:
        report.problem(
            "costs.travel",
            f"expected a PDDL function ({pddl.travel_function} ?from ?to): trips cost its value",
        )


def _check_at_place(
    item: str, spec: TaskBehaviorSpec, has_target: bool, pddl: _Pddl, report: Report
) -> None:
    if spec.nominal_duration_s is None or not spec.nominal_duration_s >= 0.0:
        report.problem(
            f"{item}.duration_s",
            f"expected a nominal duration >= 0 (only a navigation takes a trip's time), got "
            f"{spec.nominal_duration_s}",
        )
    there = AtomTemplate(pddl.robot_at, (spec.target,), True)
    if has_target and there not in spec.preconditions:
        report.problem(
            f"{item}.preconditions",
            f"expected the precondition {there}: its skill runs where the robot stands, at its "
            "target",
        )
    call = pddl.cost_call(spec.name) if pddl.has_costs else None
    if spec.cost_function is not None:
        if pddl.functions.get(spec.cost_function) != 0:
            report.problem(
                f"{item}.cost",
                f"expected a PDDL function ({spec.cost_function}) without parameters",
            )
        elif pddl.has_costs and call != (spec.cost_function, ()):
            report.warn(
                f"{item}.cost",
                f"the PDDL action does not pay ({spec.cost_function}): setting it changes nothing",
            )
    elif call is not None:
        report.problem(
            f"{item}.cost",
            f"expected `cost: {call[0]}`: the PDDL action pays ({' '.join((call[0], *call[1]))})"
            ", which a problem sets only for a behavior's cost",
        )


def _check_observables(domain: PddlDomain, pddl: _Pddl, report: Report) -> None:
    for name, observable in domain.observables.items():
        item = f"observables.{name}"
        if observable.predicate != name:
            report.problem(item, f"expected the predicate {name}, got {observable.predicate}")
        params = pddl.predicates.get(name)
        if params is None:
            report.problem(
                item,
                f"expected a PDDL predicate {name}; the domain's predicates: "
                f"{', '.join(pddl.predicates)}",
            )
            continue
        if observable.arity != len(params):
            report.problem(
                item, f"expected the predicate's arity {len(params)}, got {observable.arity}"
            )
            continue
        roles = (("object", observable.object_index), ("place", observable.place_index))
        if any(not 0 <= index < len(params) for _, index in roles):
            report.problem(item, f"expected object and place among its {len(params)} parameters")
            continue
        if observable.object_index == observable.place_index:
            report.problem(item, "expected the object and the place to be different parameters")
        if observable.object_index != 0:
            report.problem(
                f"{item}.object",
                f"expected its first parameter {params[0].name}: the knowledge base keys what "
                f"it locates on it; got {params[observable.object_index].name}",
            )
        for role, index in roles:
            declared = params[index].type
            given = getattr(observable, f"{role}_type")
            if given != declared:
                report.problem(
                    f"{item}.{role}",
                    f"expected the type of {params[index].name} in the PDDL, {declared}; got "
                    f"{given}",
                )
        if not pddl.is_location(params[observable.place_index].type):
            report.problem(
                f"{item}.place",
                f"expected a parameter of a location type ({pddl.location}): the robot goes "
                f"there to look; {params[observable.place_index].name} is a "
                f"{params[observable.place_index].type}",
            )
    specs = domain.observation_specs
    relied = {p for spec in domain.task_specs.values() for p in spec.observable}
    for kind in ObservationKind:
        item = f"observation_behaviors.{kind}"
        spec = specs.get(kind)
        if spec is None:
            report.problem(item, "expected an entry: every scheme may decide it")
            continue
        unobserved = sorted(relied - set(spec.targets))
        if unobserved:
            report.warn(
                f"{item}.targets",
                f"task behaviors rely on {', '.join(unobserved)}, which it does not target: "
                f"no {kind} can establish them",
            )
        for target in spec.targets:
            if target not in domain.observables:
                report.problem(f"{item}.targets", f"expected observables, got {target}")
        if spec.skill != "scan":
            report.problem(f"{item}.skill", f"expected scan, got {spec.skill!r}")
        if not spec.nominal_duration_s >= 0.0:
            report.problem(
                f"{item}.duration_s", f"expected a duration >= 0, got {spec.nominal_duration_s}"
            )
        if spec.max_duration_s is not None and not spec.max_duration_s > 0.0:
            report.problem(
                f"{item}.limit_s", f"expected a positive limit or none, got {spec.max_duration_s}"
            )


def _check_scenario_fit(
    domain: PddlDomain, pddl: _Pddl, scenario: Scenario, report: Report
) -> None:
    behaviors = [*domain.task_specs, *(str(k) for k in domain.observation_specs)]
    for section in ("durations_s", "limits_s"):
        for key in getattr(scenario, section):
            if key not in behaviors:
                report.problem(
                    f"scenario {section}.{key}",
                    f"expected a behavior of the domain ({', '.join(behaviors)})",
                )
    for thing in scenario.objects:
        if thing.type not in pddl.types:
            report.problem(
                f"scenario objects.{thing.name}.type",
                f"expected a PDDL type ({', '.join(sorted(pddl.types))}), got {thing.type}",
            )
    for place in scenario.world.places:
        if not pddl.is_location(place.type):
            report.problem(
                f"scenario places.{place.name}.type",
                f"expected a PDDL type of locations ({pddl.location} or a subtype), got "
                f"{place.type}",
            )
    names = {o.name for o in scenario.objects} | {p.name for p in scenario.world.places}
    for index, text in enumerate(scenario.tasks):
        item = f"scenario tasks[{index}]"
        try:
            goal = Fact.parse(text)
        except ValueError as exc:
            report.problem(item, str(exc))
            continue
        params = pddl.predicates.get(goal.predicate)
        if params is None or len(params) != len(goal.args):
            report.problem(item, f"expected an atom of a PDDL predicate, got {goal}")
            continue
        unknown = [a for a in goal.args if a not in names and a not in pddl.constants]
        if unknown:
            report.problem(item, f"expected names of the scenario, got {', '.join(unknown)}")
            continue
        objects = domain.goal_objects(goal)
        if not objects:
            report.problem(item, f"expected goal_objects({goal}) to name what it is about")
        for obj in objects:
            if domain.locator_of(obj) is None:
                continue
            tiers = domain.search_places(obj, None)
            found = [p for tier in tiers for p in tier]
            if not found:
                report.problem(
                    f"search_places({obj})", "expected places to look, by its locating predicate"
                )
            elif not set(found) <= names:
                report.problem(
                    f"search_places({obj})",
                    f"expected places of the scenario, got {', '.join(sorted(set(found) - names))}",
                )


# -- planning ---------------------------------------------------------------------------------


def _check_plan(
    domain: PddlDomain,
    scenario: Scenario,
    planner: TaskPlanner,
    travel: Travel,
    report: Report,
    timeout_s: float,
) -> None:
    state: PlanningState | None = None
    with report.guard("initial_state", "initial_state()"):
        state = domain.initial_state()
    if state is None:
        return
    steps: tuple[TaskStep, ...] | None = None
    with report.guard("plan", f"planning the initial state with {planner.name}"):
        outcome = domain.plan(state, travel, planner, timeout_s=timeout_s, plan_id=PLAN_ID)
        if outcome.result.solved:
            steps = outcome.steps
        else:
            result = outcome.result
            report.problem(
                "plan",
                f"expected {planner.name} to solve the scenario's initial state "
                f"({len(state.goals)} goal(s)); it says {result.status}: {result.message}",
            )
    if steps is None:
        return
    with report.guard("to_steps", "checking the plan's steps"):
        _check_steps(domain, scenario, state, steps, report)


def _check_steps(
    domain: PddlDomain,
    scenario: Scenario,
    state: PlanningState,
    steps: Sequence[TaskStep],
    report: Report,
) -> None:
    robot_at = domain.robot_location_predicate()
    facts = {*state.facts, Fact(robot_at, (state.robot_at,))}
    wildcards = False  # a stand-in's facts are left out from then on
    places = {p.name for p in scenario.world.places}
    objects = {o.name for o in scenario.objects}
    missing_named: set[str] = set()
    for step in steps:
        item = f"plan step {step.step_id} {step.behavior}({', '.join(step.args)})"
        spec = domain.task_specs.get(step.behavior)
        if spec is None:
            report.problem(item, f"expected a task behavior ({', '.join(domain.task_specs)})")
            return
        if len(step.args) != len(spec.parameters):
            report.problem(
                item,
                f"expected {len(spec.parameters)} arguments: a plan that reaches "
                f"{', '.join(step.missing) or 'its objects'} once found (a placeholder step "
                "means no plan does, even at a stand-in place)",
            )
            return
        unknown = set(step.missing) - set(state.unlocated)
        if unknown:
            report.problem(item, f"expected missing objects among the unlocated, got {unknown}")
        missing_named |= set(step.missing)
        if WILDCARD in step.args and not step.missing:
            report.problem(item, "expected a step at a stand-in place to say what it is missing")
        if not (math.isfinite(step.estimate_s) and step.estimate_s >= 0.0):
            report.problem(item, f"expected a finite estimate >= 0, got {step.estimate_s}")
        if step.max_duration_s != spec.max_duration_s:
            report.problem(
                item,
                f"expected the behavior's limit {spec.max_duration_s}, got {step.max_duration_s}",
            )
        binding = spec.bind(step.args)
        for atom in spec.preconditions:
            fact = atom.ground(binding)
            if WILDCARD in fact.args:
                continue
            if atom.positive and fact not in facts:
                report.problem(
                    item,
                    f"expected its precondition {fact} to hold after the steps before it; "
                    "the plan's actions disagree with the behavior specs",
                )
                return
            if not atom.positive and not wildcards and fact in facts:
                report.problem(item, f"expected {fact} to be false after the steps before it")
                return
        added, deleted = spec.ground_effects(step.args)
        for fact in deleted:
            facts.discard(fact)
        for fact in added:
            if WILDCARD in fact.args:
                wildcards = True
            else:
                facts.add(fact)
        if WILDCARD in step.args or step.missing:
            continue
        _check_skill_goal(item, domain, spec, step, places, objects, report)
    for goal in state.goals:
        if goal not in facts:
            report.problem("plan", f"expected the steps to make every goal true; {goal} is not")
    for obj in sorted(set(state.unlocated) - missing_named):
        report.problem(
            "plan", f"expected the steps that need {obj} (unlocated) to say it is missing"
        )


def _check_skill_goal(
    item: str,
    domain: PddlDomain,
    spec: TaskBehaviorSpec,
    step: TaskStep,
    places: set[str],
    objects: set[str],
    report: Report,
) -> None:
    target = spec.target_place(step.args)
    if step.target_place != target:
        report.problem(item, f"expected target_place {target}, got {step.target_place}")
    goal: SkillGoal | None = None
    with report.guard(item, "skill_goal(step)"):
        goal = domain.skill_goal(step)
    if goal is None:
        return
    kind = _GOAL_KIND.get(spec.skill)
    if kind is None or not isinstance(goal, kind):
        report.problem(item, f"expected a skill goal for {spec.skill}, got {goal!r}")
        return
    named: list[tuple[str, str | None, set[str]]] = []
    if isinstance(goal, NavigateGoal):
        named.append(("place", goal.place, places))
    elif isinstance(goal, PickGoal):
        named += [("object", goal.object, objects), ("place", goal.place, places)]
    elif isinstance(goal, PlaceGoal):
        named.append(("place", goal.place, places))
        if goal.object is not None:  # None: the only object carried
            named.append(("object", goal.object, objects))
        if goal.recipient is not None:
            named.append(("recipient", goal.recipient, objects))
    for role, value, known in named:
        if value is None or value not in known:
            report.problem(item, f"expected its skill goal's {role} in the scenario, got {value}")
    if isinstance(goal, NavigateGoal | PickGoal | PlaceGoal) and goal.place != target:
        report.problem(item, f"expected its skill goal at {target}, got {goal.place}")
