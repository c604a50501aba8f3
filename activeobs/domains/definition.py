"""A domain definition on disk: a PDDL domain plus a YAML file mapping its actions to behaviors.

A domain directory holds `domain.pddl` (types, predicates, actions, optional action costs) and
`behaviors.yaml` (which skill runs each action, its duration and limit, which preconditions are
observable, and the domain's observation behaviors). `DomainDefinition.load` reads and checks
both; `task_specs` / `observation_specs` turn them into behavior specs for a scenario, and
`new_problem` gives a fresh unified_planning problem with the domain's types, fluents, actions
and cost metric, to which a domain module adds objects, the initial state and the goals.
See docs/domains.md.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from unified_planning.io import PDDLReader
from unified_planning.model import FNode, InstantaneousAction, Problem

from activeobs.core.errors import ActiveObsError
from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.specs import (
    AtomTemplate,
    ObservationBehaviorSpec,
    Parameter,
    TaskBehaviorSpec,
)
from activeobs.scenario.schema import Durations, Limits, Scenario
from activeobs.scenario.yaml_io import StrictLoader

DOMAIN_FILE = "domain.pddl"
BEHAVIORS_FILE = "behaviors.yaml"


class DomainError(ActiveObsError):
    """A domain directory is invalid. `problems` holds one line per problem."""

    def __init__(self, path: Path, problems: list[str]) -> None:
        self.path = path
        self.problems = problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{path}: {len(problems)} problem(s)\n{lines}")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


ParamName = Annotated[str, Field(pattern=r"^[A-Za-z][\w-]*$")]


class TaskBehaviorEntry(_Model):
    skill: str
    target: ParamName
    travel: tuple[ParamName, ParamName] | None = None
    duration: str | None = Field(None, description="a field of the scenario's durations")
    limit: str | None = Field(None, description="a field of the scenario's limits")
    observable: tuple[str, ...] = ()
    serves: tuple[str, ...] = ()

    @model_validator(mode="after")
    def _one_duration(self) -> TaskBehaviorEntry:
        if (self.travel is None) == (self.duration is None):
            raise ValueError("give exactly one of `travel` and `duration`")
        return self


class ObservationBehaviorEntry(_Model):
    target: str
    skill: str
    duration: str
    limit: str | None = None
    trigger: str
    result: str


class BehaviorsFile(_Model):
    task_behaviors: dict[str, TaskBehaviorEntry]
    observation_behaviors: dict[ObservationKind, ObservationBehaviorEntry]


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
            raise DomainError(path, problems)

    @classmethod
    def load(cls, directory: Path) -> DomainDefinition:
        domain_path = directory / DOMAIN_FILE
        behaviors_path = directory / BEHAVIORS_FILE
        try:
            # YAML 1.2 scalars, so that a predicate named `on` stays a string.
            raw = yaml.load(behaviors_path.read_text(), Loader=StrictLoader)
            behaviors = BehaviorsFile.model_validate(raw)
        except ValidationError as exc:
            problems = [
                f"{'.'.join(str(p) for p in err['loc'])}: {err['msg']}" for err in exc.errors()
            ]
            raise DomainError(behaviors_path, problems) from exc
        except yaml.YAMLError as exc:
            raise DomainError(behaviors_path, [str(exc)]) from exc
        return cls(directory, domain_path.read_text(), behaviors)

    @property
    def has_action_costs(self) -> bool:
        return bool(self.template.quality_metrics)

    def new_problem(self, name: str) -> Problem:
        """A problem with the domain's types, fluents, constants, actions and cost metric."""
        problem = self.template.clone()
        problem.name = name
        return problem

    def task_specs(self, scenario: Scenario) -> dict[str, TaskBehaviorSpec]:
        """One spec per action, with durations and limits taken from the scenario."""
        specs: dict[str, TaskBehaviorSpec] = {}
        for action in self.template.actions:
            assert isinstance(action, InstantaneousAction)  # checked when loading
            entry = self.behaviors.task_behaviors[action.name]
            specs[action.name] = TaskBehaviorSpec(
                name=action.name,
                parameters=tuple(Parameter(f"?{p.name}", p.type.name) for p in action.parameters),
                preconditions=_preconditions(action),
                effects=_effects(action),
                observable=entry.observable,
                skill=entry.skill,
                target=f"?{entry.target}",
                travel=None
                if entry.travel is None
                else (f"?{entry.travel[0]}", f"?{entry.travel[1]}"),
                nominal_duration_s=(
                    None if entry.duration is None else _field(scenario.durations, entry.duration)
                ),
                max_duration_s=None
                if entry.limit is None
                else _limit(scenario.limits, entry.limit),
                serves=entry.serves,
            )
        return specs

    def observation_specs(
        self, scenario: Scenario
    ) -> dict[ObservationKind, ObservationBehaviorSpec]:
        return {
            kind: ObservationBehaviorSpec(
                kind=kind,
                target_predicate=entry.target,
                trigger=entry.trigger,
                result=entry.result,
                skill=entry.skill,
                nominal_duration_s=_field(scenario.durations, entry.duration),
                max_duration_s=None
                if entry.limit is None
                else _limit(scenario.limits, entry.limit),
            )
            for kind, entry in sorted(self.behaviors.observation_behaviors.items())
        }


def _parse_template(path: Path, pddl_text: str) -> Problem:
    """Parse the domain with an empty problem, so that unified_planning turns `total-cost`
    increases into an action-cost metric (it only does so when a problem minimizes it)."""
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
        raise DomainError(path / DOMAIN_FILE, [f"{type(exc).__name__}: {exc}"]) from exc
    problem.name = name
    return problem


def _check(template: Problem, behaviors: BehaviorsFile) -> list[str]:
    problems: list[str] = []
    actions = {a.name: a for a in template.actions}
    fluents = {f.name for f in template.fluents}
    for missing in sorted(set(actions) - set(behaviors.task_behaviors)):
        problems.append(f"action {missing} has no entry in task_behaviors")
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
        params = {p.name for p in action.parameters}
        used = [entry.target, *(entry.travel or ())]
        problems += [f"task_behaviors.{name}: no parameter ?{p}" for p in used if p not in params]
        for predicate in entry.observable:
            if predicate not in fluents:
                problems.append(f"task_behaviors.{name}.observable: no predicate {predicate}")
        for served in entry.serves:
            if served not in actions:
                problems.append(f"task_behaviors.{name}.serves: no action {served}")
        if entry.duration is not None and entry.duration not in Durations.model_fields:
            problems.append(
                f"task_behaviors.{name}.duration: no field {entry.duration} in durations"
            )
        if entry.limit is not None and entry.limit not in Limits.model_fields:
            problems.append(f"task_behaviors.{name}.limit: no field {entry.limit} in limits")
    for kind, obs in sorted(behaviors.observation_behaviors.items()):
        if obs.target not in fluents:
            problems.append(f"observation_behaviors.{kind}.target: no predicate {obs.target}")
        if obs.duration not in Durations.model_fields:
            problems.append(f"observation_behaviors.{kind}.duration: no field {obs.duration}")
        if obs.limit is not None and obs.limit not in Limits.model_fields:
            problems.append(f"observation_behaviors.{kind}.limit: no field {obs.limit}")
    return problems


def _field(durations: Durations, name: str) -> float:
    value = getattr(durations, name)
    assert isinstance(value, float)  # checked against the model's fields when loading
    return value


def _limit(limits: Limits, name: str) -> float | None:
    value = getattr(limits, name)
    assert value is None or isinstance(value, float)
    return value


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
