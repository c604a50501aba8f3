"""A domain definition on disk: a PDDL domain plus a YAML file mapping its actions to behaviors.

A domain directory holds `domain.pddl` (types, predicates, actions, optional action costs) and
`behaviors.yaml`:

- `observables`: the predicates the robot can observe, and which of their parameters is the
  object and which the place (an object is at one place at a time);
- `task_behaviors`: one entry per PDDL action: the skill that runs it and which of its
  parameters the skill gets, where the robot must be, its nominal duration (or the two
  parameters it travels between) and its maximum execution time, and a PDDL function to set to
  its duration when the plan should pay for it;
- `observation_behaviors`: search (pi_s) and verify (pi_o), their duration and limit;
- `robot`: the predicate saying where the robot is, the constant for "not at a place", and the
  robot's own facts at the start (an empty hand);
- `plugin` (optional): a `module:Class` subclass of `PddlDomain` with hooks of its own.

`DomainDefinition.load` reads and checks both files, with one line per problem. Durations and
limits of the file are defaults: a scenario may override them per behavior name. See
docs/domains.md.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from unified_planning.model import FNode, InstantaneousAction, Problem

from activeobs.core.errors import ActiveObsError, ScenarioError
from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.facts import Fact
from activeobs.domain.specs import (
    NAVIGATE,
    AtomTemplate,
    Observable,
    ObservationBehaviorSpec,
    Parameter,
    TaskBehaviorSpec,
)
from activeobs.planning.up_setup import import_engines
from activeobs.scenario.problems import Problem as FieldProblem
from activeobs.scenario.problems import format_loc
from activeobs.scenario.schema_errors import translate_errors
from activeobs.scenario.yaml_io import YamlDocument, read_yaml

DOMAIN_FILE = "domain.pddl"
BEHAVIORS_FILE = "behaviors.yaml"

# What a robot backend offers (activeobs.robot.skills), and the arguments each takes from a
# behavior: required, then optional.
SKILLS: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = MappingProxyType(
    {
        NAVIGATE: ((), ()),
        "pick": (("object", "place"), ()),
        "place": (("object", "place"), ("recipient",)),
        "scan": ((), ()),
    }
)


class DomainError(ActiveObsError):
    """A domain directory is invalid. `problems` holds one line per problem, each starting
    with the file (and line, where known) it is about."""

    def __init__(self, path: Path, problems: list[str]) -> None:
        self.path = path
        self.problems = [p if p.startswith(f"{path}") else f"{path}: {p}" for p in problems]
        if len(self.problems) == 1:
            super().__init__(self.problems[0])
            return
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"{path}: {len(self.problems)} problem(s)\n{lines}")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


ParamName = Annotated[str, Field(pattern=r"^[A-Za-z][\w-]*$")]
Seconds = Annotated[float, Field(ge=0.0, le=86400.0)]


class RobotEntry(_Model):
    at: str = Field("robot-at", description="predicate(location): where the robot is")
    here: str = Field("here", description="constant: the robot's position when not at a place")
    initial: tuple[str, ...] = Field((), description="the robot's own facts at the start")


class CostsEntry(_Model):
    travel: str = Field("travel-cost", description="function(from, to): what a trip costs")
    units_per_s: Annotated[int, Field(ge=1, le=1000)] = 10


class ObservableEntry(_Model):
    object: ParamName
    place: ParamName


class TaskBehaviorEntry(_Model):
    skill: str
    target: ParamName
    args: dict[str, ParamName] = Field(default_factory=dict)
    travel: tuple[ParamName, ParamName] | None = None
    duration_s: Seconds | None = None
    limit_s: Seconds | None = None
    cost: str | None = Field(None, description="a PDDL function set to the nominal duration")

    @model_validator(mode="after")
    def _one_duration(self) -> TaskBehaviorEntry:
        if (self.travel is None) == (self.duration_s is None):
            raise ValueError("give exactly one of `travel` and `duration_s`")
        return self


class ObservationBehaviorEntry(_Model):
    skill: str = "scan"
    targets: tuple[str, ...] = Field((), description="observable predicates; empty: all")
    duration_s: Seconds
    limit_s: Seconds | None = None
    trigger: str
    result: str


class RoutingEntry(_Model):
    """Deliveries with capacity 1, for the `ortools-routing` planner: a goal `goal(object,
    place)` is served by `pick` at the object's place, then `drop` at the goal's place."""

    goal: str = Field(description="an observable predicate: where a delivery puts its object")
    pick: str = Field(description="the task behavior that picks the object up (skill pick)")
    drop: str = Field(description="the task behavior that puts it down (skill place)")


class BehaviorsFile(_Model):
    robot: RobotEntry = RobotEntry()
    costs: CostsEntry = CostsEntry()
    observables: dict[str, ObservableEntry]
    task_behaviors: dict[str, TaskBehaviorEntry]
    observation_behaviors: dict[ObservationKind, ObservationBehaviorEntry]
    routing: RoutingEntry | None = None
    plugin: str | None = Field(None, description="module:Class of a PddlDomain subclass")


_DOMAIN_NAME = re.compile(r"\(\s*define\s*\(\s*domain\s+([^\s()]+)", re.IGNORECASE)
_ACTION_COSTS = re.compile(r":action-costs\b", re.IGNORECASE)


class DomainDefinition:
    """A parsed and checked domain directory. Parse once, then build many problems."""

    def __init__(self, path: Path, pddl_text: str, behaviors: BehaviorsFile) -> None:
        self.path = path
        self.pddl_text = pddl_text
        self.behaviors = behaviors
        self.template = _parse_template(path, pddl_text)
        self.name = str(self.template.name)
        problems = _check(self.template, behaviors)
        if problems:
            raise DomainError(path / BEHAVIORS_FILE, problems)

    @classmethod
    def load(cls, directory: Path) -> DomainDefinition:
        domain_path = directory / DOMAIN_FILE
        behaviors_path = directory / BEHAVIORS_FILE
        for path in (domain_path, behaviors_path):
            if not path.is_file():
                raise DomainError(directory, [f"{path.name}: missing; a domain folder holds it"])
        source = str(behaviors_path)
        try:
            document = read_yaml(behaviors_path.read_text(encoding="utf-8"), source)
        except ScenarioError as exc:  # a YAML syntax error, already one line with its place
            raise DomainError(behaviors_path, exc.problems) from None
        except UnicodeDecodeError as exc:
            raise DomainError(behaviors_path, [f"not UTF-8 text ({exc.reason})"]) from None
        try:
            behaviors = BehaviorsFile.model_validate(document.data)
        except ValidationError as exc:
            problems = translate_errors(exc.errors(include_url=False), BehaviorsFile)
            raise DomainError(behaviors_path, [_at(document, p) for p in problems]) from None
        try:
            return cls(directory, domain_path.read_text(encoding="utf-8"), behaviors)
        except DomainError as exc:
            if exc.path != behaviors_path:
                raise
            # The checks name a field path: give each its line in the file.
            located = [_at(document, _as_problem(p, source)) for p in exc.problems]
            raise DomainError(behaviors_path, located) from None

    # -- what the PDDL says ----------------------------------------------------------------------

    @property
    def has_action_costs(self) -> bool:
        return bool(self.template.quality_metrics)

    @cached_property
    def type_parents(self) -> Mapping[str, str | None]:
        """Every user type and its parent type (None at the top)."""
        return MappingProxyType(
            {
                t.name: (t.father.name if t.father is not None else None)
                for t in self.template.user_types
            }
        )

    def is_a(self, type_name: str, ancestor: str) -> bool:
        """Whether `type_name` is `ancestor` or one of its subtypes."""
        current: str | None = type_name
        while current is not None:
            if current == ancestor:
                return True
            current = self.type_parents.get(current)
        return False

    @cached_property
    def predicates(self) -> Mapping[str, tuple[Parameter, ...]]:
        """Boolean fluents and their typed parameters."""
        return MappingProxyType(
            {
                f.name: tuple(Parameter(f"?{p.name}", p.type.name) for p in f.signature)
                for f in self.template.fluents
                if f.type.is_bool_type()
            }
        )

    @cached_property
    def observables(self) -> Mapping[str, Observable]:
        out = {}
        for name, entry in self.behaviors.observables.items():
            params = self.predicates[name]
            names = [p.name for p in params]
            obj, place = names.index(f"?{entry.object}"), names.index(f"?{entry.place}")
            out[name] = Observable(
                name, len(params), obj, place, params[obj].type, params[place].type
            )
        return MappingProxyType(out)

    def new_problem(self, name: str) -> Problem:
        """A problem with the domain's types, fluents, constants, actions and cost metric."""
        problem = self.template.clone()
        problem.name = name
        return problem

    # -- behavior specs for a scenario ----------------------------------------------------------

    def task_specs(
        self,
        durations_s: Mapping[str, float] | None = None,
        limits_s: Mapping[str, float | None] | None = None,
    ) -> dict[str, TaskBehaviorSpec]:
        """One spec per action; a scenario's durations and limits override the file's."""
        durations_s = durations_s or {}
        limits_s = limits_s or {}
        specs: dict[str, TaskBehaviorSpec] = {}
        for action in self.template.actions:
            assert isinstance(action, InstantaneousAction)  # checked when loading
            entry = self.behaviors.task_behaviors[action.name]
            preconditions = _preconditions(action)
            observable = tuple(
                dict.fromkeys(
                    a.predicate for a in preconditions if a.predicate in self.behaviors.observables
                )
            )
            duration = durations_s.get(action.name, entry.duration_s)
            specs[action.name] = TaskBehaviorSpec(
                name=action.name,
                parameters=tuple(Parameter(f"?{p.name}", p.type.name) for p in action.parameters),
                preconditions=preconditions,
                effects=_effects(action),
                observable=observable,
                skill=entry.skill,
                target=f"?{entry.target}",
                skill_args=tuple((k, f"?{v}") for k, v in sorted(entry.args.items())),
                travel=None
                if entry.travel is None
                else (f"?{entry.travel[0]}", f"?{entry.travel[1]}"),
                nominal_duration_s=None if entry.travel is not None else duration,
                max_duration_s=limits_s.get(action.name, entry.limit_s),
                cost_function=entry.cost,
            )
        return specs

    def observation_specs(
        self,
        durations_s: Mapping[str, float] | None = None,
        limits_s: Mapping[str, float | None] | None = None,
    ) -> dict[ObservationKind, ObservationBehaviorSpec]:
        durations_s = durations_s or {}
        limits_s = limits_s or {}
        return {
            kind: ObservationBehaviorSpec(
                kind=kind,
                targets=entry.targets or tuple(self.behaviors.observables),
                trigger=entry.trigger,
                result=entry.result,
                skill=entry.skill,
                nominal_duration_s=durations_s.get(str(kind), entry.duration_s),
                max_duration_s=limits_s.get(str(kind), entry.limit_s),
            )
            for kind, entry in sorted(self.behaviors.observation_behaviors.items())
        }

    def behavior_names(self) -> tuple[str, ...]:
        """Task behaviors, then observation behaviors: the keys of durations and limits."""
        return (
            *self.behaviors.task_behaviors,
            *(str(k) for k in self.behaviors.observation_behaviors),
        )

    def travel_behaviors(self) -> tuple[str, ...]:
        return tuple(n for n, e in self.behaviors.task_behaviors.items() if e.travel is not None)

    def initial_robot_facts(self) -> tuple[Fact, ...]:
        return tuple(Fact.parse(text) for text in self.behaviors.robot.initial)


def _parse_template(path: Path, pddl_text: str) -> Problem:
    """Parse the domain with an empty problem, so that unified_planning turns `total-cost`
    increases into an action-cost metric (it only does so when a problem minimizes it)."""
    from unified_planning.io import PDDLReader

    import_engines()  # before the reader makes the environment, which imports them
    match = _DOMAIN_NAME.search(pddl_text)
    if match is None:
        raise DomainError(path / DOMAIN_FILE, ["no (define (domain NAME) ...) found"])
    name = match.group(1)
    if _ACTION_COSTS.search(pddl_text):
        problem_text = (
            f"(define (problem {name}-template) (:domain {name}) (:init (= (total-cost) 0))"
            " (:goal (and)) (:metric minimize (total-cost)))"
        )
    else:
        problem_text = f"(define (problem {name}-template) (:domain {name}) (:init) (:goal (and)))"
    try:
        problem = PDDLReader().parse_problem_string(pddl_text, problem_text)
    except Exception as exc:  # the reader raises several unrelated types for bad PDDL
        raise DomainError(path / DOMAIN_FILE, [f"{type(exc).__name__}: {exc}"]) from None
    problem.name = name
    return problem


def _at(document: YamlDocument, problem: FieldProblem) -> str:
    line = document.line_of(problem.loc)
    where = f"{document.source}:{line}" if line is not None else document.source
    return f"{where}: {format_loc(problem.loc)}: {problem.message}"


def _as_problem(text: str, source: str) -> FieldProblem:
    """A check's line (`[source: ]a.b.c: message`) back as a field path and a message."""
    text = text.removeprefix(f"{source}: ")
    head, sep, message = text.partition(": ")
    if not sep or " " in head:
        return FieldProblem((), text)
    return FieldProblem(tuple(head.split(".")), message)


def _check(template: Problem, behaviors: BehaviorsFile) -> list[str]:
    """Every disagreement between behaviors.yaml and the PDDL, one line each."""
    problems: list[str] = []
    actions = {a.name: a for a in template.actions}
    fluents = {f.name: f for f in template.fluents}
    predicates = {n: f for n, f in fluents.items() if f.type.is_bool_type()}
    functions = {n: f for n, f in fluents.items() if not f.type.is_bool_type()}
    constants = {o.name for o in template.all_objects}

    robot = behaviors.robot
    at = predicates.get(robot.at)
    if at is None or len(at.signature) != 1:
        problems.append(f"robot.at: no predicate {robot.at} with one parameter (a location)")
    if robot.here not in constants:
        problems.append(f"robot.here: no constant {robot.here} in the PDDL domain")
    for index, text in enumerate(robot.initial):
        try:
            fact = Fact.parse(text)
        except ValueError as exc:
            problems.append(f"robot.initial[{index}]: {exc}")
            continue
        if fact.predicate not in predicates:
            problems.append(f"robot.initial[{index}]: no predicate {fact.predicate}")

    for name, observable in sorted(behaviors.observables.items()):
        fluent = predicates.get(name)
        if fluent is None:
            problems.append(f"observables.{name}: no predicate {name} in the PDDL domain")
            continue
        params = [p.name for p in fluent.signature]
        for role in ("object", "place"):
            if getattr(observable, role) not in params:
                problems.append(
                    f"observables.{name}.{role}: no parameter ?{getattr(observable, role)}"
                )
        if observable.object == observable.place:
            problems.append(f"observables.{name}: object and place must differ")
        elif params and params[0] != observable.object:
            # The knowledge base keys a functional predicate on its leading arguments.
            problems.append(f"observables.{name}.object: expected its first parameter ?{params[0]}")

    for missing in sorted(set(actions) - set(behaviors.task_behaviors)):
        problems.append(f"action {missing} has no entry in task_behaviors")
    uses_travel = False
    for name, entry in sorted(behaviors.task_behaviors.items()):
        action = actions.get(name)
        if action is None:
            problems.append(f"task_behaviors.{name}: no such action in the PDDL domain")
            continue
        if not isinstance(action, InstantaneousAction):
            problems.append(f"action {name}: only instantaneous actions are supported")
            continue
        try:
            _preconditions(action)
        except ValueError as exc:
            problems.append(
                f"action {name}: preconditions must be a conjunction of literals ({exc})"
            )
        action_params = {p.name for p in action.parameters}
        used = [entry.target, *(entry.travel or ()), *entry.args.values()]
        problems += [
            f"task_behaviors.{name}: no parameter ?{p}" for p in used if p not in action_params
        ]
        # A scan is an observation's skill: a task behavior that scans would have no goal.
        skill = SKILLS.get(entry.skill) if entry.skill != "scan" else None
        if skill is None:
            problems.append(
                f"task_behaviors.{name}.skill: unknown skill {entry.skill!r}; known: "
                f"{', '.join(s for s in SKILLS if s != 'scan')}"
            )
        else:
            required, optional = skill
            for arg in required:
                if arg not in entry.args:
                    problems.append(f"task_behaviors.{name}.args: {entry.skill} needs {arg}")
            for arg in entry.args:
                if arg not in (*required, *optional):
                    problems.append(
                        f"task_behaviors.{name}.args: {entry.skill} takes no argument {arg!r}"
                    )
        if entry.travel is not None:
            uses_travel = True
        if entry.cost is not None:
            cost = functions.get(entry.cost)
            if cost is None or cost.signature:
                problems.append(
                    f"task_behaviors.{name}.cost: no function ({entry.cost}) without parameters"
                )
    if uses_travel and template.quality_metrics:  # without action costs, trips cost nothing
        travel = functions.get(behaviors.costs.travel)
        if travel is None or len(travel.signature) != 2:
            problems.append(
                f"costs.travel: no function ({behaviors.costs.travel} ?from ?to) in the domain"
            )
    for kind, obs in sorted(behaviors.observation_behaviors.items()):
        for target in obs.targets:
            if target not in behaviors.observables:
                problems.append(
                    f"observation_behaviors.{kind}.targets: {target} is not an observable"
                )
        if obs.skill != "scan":
            problems.append(f"observation_behaviors.{kind}.skill: expected scan")
    if behaviors.routing is not None:
        problems += _check_routing(behaviors.routing, behaviors, actions)
    return problems


def _check_routing(
    routing: RoutingEntry, behaviors: BehaviorsFile, actions: Mapping[str, InstantaneousAction]
) -> list[str]:
    problems: list[str] = []
    if routing.goal not in behaviors.observables:
        problems.append(f"routing.goal: {routing.goal} is not an observable")
    for key, name, skill in (("pick", routing.pick, "pick"), ("drop", routing.drop, "place")):
        entry = behaviors.task_behaviors.get(name)
        if entry is None or entry.skill != skill:
            problems.append(f"routing.{key}: no task behavior {name} with skill {skill}")
    drop = behaviors.task_behaviors.get(routing.drop)
    action = actions.get(routing.drop)
    if drop is not None and action is not None and routing.goal in behaviors.observables:
        wanted = (drop.args.get("object"), drop.args.get("place"))
        adds = {
            tuple(str(a) for a in e.fluent.args)
            for e in action.effects
            if e.fluent.fluent().name == routing.goal and e.value.is_true()
        }
        if wanted not in adds:
            problems.append(
                f"routing.drop: {routing.drop} does not make {routing.goal}(?{wanted[0]}, "
                f"?{wanted[1]}) true"
            )
    return problems


def _literals(node: FNode) -> list[FNode]:
    """The conjuncts of a precondition (nested and-s flattened)."""
    if node.is_and():
        return [leaf for arg in node.args for leaf in _literals(arg)]
    return [node]


def _atom(node: FNode, positive: bool = True) -> AtomTemplate:
    if node.is_not():
        return _atom(node.arg(0), not positive)
    if not node.is_fluent_exp():
        raise ValueError(f"not a literal: {node}")
    args = tuple(
        f"?{a.parameter().name}" if a.is_parameter_exp() else a.object().name for a in node.args
    )
    return AtomTemplate(node.fluent().name, args, positive)


def _preconditions(action: InstantaneousAction) -> tuple[AtomTemplate, ...]:
    return tuple(_atom(leaf) for pre in action.preconditions for leaf in _literals(pre))


def _effects(action: InstantaneousAction) -> tuple[AtomTemplate, ...]:
    atoms = []
    for effect in action.effects:
        if effect.fluent.type.is_bool_type() and effect.value.is_bool_constant():
            atoms.append(_atom(effect.fluent, effect.value.bool_constant_value()))
    return tuple(atoms)
