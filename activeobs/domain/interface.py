"""The one interface through which the agents use a domain.

A `Domain` turns what the robot believes into a planning problem and a plan into task steps,
says which predicates the robot observes and which behaviors are navigations, turns a task step
into a skill goal and into the knowledge its success adds, and says where to search for an
object. The agents, the knowledge base, the schemes and the runtime know nothing else about a
domain; `activeobs.domains.pddl.PddlDomain` implements it from a PDDL domain and a
behaviors.yaml, and a domain may subclass that for hooks of its own.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.specs import Observable, ObservationBehaviorSpec, TaskBehaviorSpec
from activeobs.planning.result import PlanResult
from activeobs.robot.skills import SkillGoal

if TYPE_CHECKING:  # a process that only reads a domain loads no planner
    from activeobs.planning.cache import PlanMemo
    from activeobs.planning.engines import TaskPlanner


class Travel(Protocol):
    """Travel times in seconds between named locations (places, or the domain's `here`: the
    robot's pose), asked for all at once; math.inf where there is no path."""

    def __call__(self, pairs: Sequence[tuple[str, str]]) -> Sequence[float]: ...


def _sorted_facts(facts: object) -> tuple[Fact, ...]:
    return tuple(sorted(set(facts)))  # type: ignore[call-overload]


@dataclass(frozen=True)
class PlanningState:
    """What the task planner plans from.

    `facts`: the robot's own facts (an empty hand) and the believed facts the plan may rely on
    (where the objects of the goals are). `goals`: the facts still to make true. `unlocated`:
    objects of the goals whose place nobody knows; the plan for them is made on the assumption
    that they are where a search would look first, and its steps are marked as missing them.
    """

    robot_at: str
    facts: tuple[Fact, ...]
    goals: tuple[Fact, ...]
    unlocated: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        # Own sorted copies: the same state is the same key, whatever order it came in.
        object.__setattr__(self, "facts", _sorted_facts(self.facts))
        object.__setattr__(self, "goals", tuple(dict.fromkeys(self.goals)))
        object.__setattr__(self, "unlocated", tuple(sorted(set(self.unlocated))))


@dataclass(frozen=True)
class PlanOutcome:
    """A planner's result and, when it SOLVED, the task steps (empty otherwise)."""

    result: PlanResult
    steps: tuple[TaskStep, ...]


class Domain(ABC):
    """A robot domain for one scenario."""

    name: str

    @property
    @abstractmethod
    def task_specs(self) -> Mapping[str, TaskBehaviorSpec]: ...

    @property
    @abstractmethod
    def observation_specs(self) -> Mapping[ObservationKind, ObservationBehaviorSpec]: ...

    @property
    @abstractmethod
    def observables(self) -> Mapping[str, Observable]:
        """The predicates the robot can observe, by name."""

    @property
    @abstractmethod
    def here(self) -> str:
        """The location name of the robot when it is not at a place."""

    @abstractmethod
    def locator_of(self, obj: str) -> Observable | None:
        """The observable predicate that says where `obj` is; None for what is not located."""

    @abstractmethod
    def place_type(self, place: str) -> str | None:
        """The type of a place (None for what is not a place)."""

    @abstractmethod
    def initial_robot_facts(self) -> tuple[Fact, ...]:
        """The robot's own facts at the start of a run (not observed: it knows them)."""

    @abstractmethod
    def goal_objects(self, goal: Fact) -> tuple[str, ...]:
        """The objects a goal is about, that the plan must find: the object of
        at(object, destination), the item and the recipient of delivered(item, recipient)."""

    @abstractmethod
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
        """Plan for `state`; steps for objects in `state.unlocated` are marked missing."""

    @abstractmethod
    def skill_goal(self, step: TaskStep) -> SkillGoal:
        """The skill goal that runs `step` on the robot."""

    @abstractmethod
    def search_places(self, obj: str, last_known: str | None) -> tuple[tuple[str, ...], ...]:
        """Where to look for `obj`, in tiers: every place of a tier before the next tier.

        `last_known` is where it was last believed, if anywhere: a domain with regions looks
        through that region first."""

    # -- derived, the same for every domain -----------------------------------------------------

    def is_navigation(self, behavior: str) -> bool:
        spec = self.task_specs.get(behavior)
        return spec is not None and spec.is_navigation

    def navigations(self) -> frozenset[str]:
        return frozenset(name for name, spec in self.task_specs.items() if spec.is_navigation)

    def effects(self, step: TaskStep) -> tuple[tuple[Fact, ...], tuple[Fact, ...]]:
        """(added, deleted) facts when `step` succeeds, from its PDDL effects."""
        return self.task_specs[step.behavior].ground_effects(step.args)

    def task_object(self, goal: Fact) -> str:
        """The object that names a task in reports: the first object of its goal."""
        objects = self.goal_objects(goal)
        return objects[0] if objects else str(goal)
