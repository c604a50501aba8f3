"""Behavior specifications: what a domain's task and observation behaviors are, as data.

A task behavior spec is one PDDL action seen from the robot's side: its parameters,
preconditions and effects (read from the PDDL), which preconditions the robot can observe, which
skill runs it with which of its parameters, how long it should take and how long it may take. An
observation behavior spec describes pi_s (search) or pi_o (verify): the predicates it
establishes, when it is triggered and what it reports. An observable predicate says which of its
parameters is the object and which the place: the robot sees an object at one place at a time.
Specs are built by a domain definition (`activeobs.domains`) from its files and a scenario;
nothing here knows about a particular domain.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import msgspec

from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.facts import Fact

NAVIGATE = "navigate"  # the skill of the behaviors an observation may suspend


class AtomTemplate(msgspec.Struct, frozen=True):
    """A literal over parameters, such as at(?o, ?p) or not hand-empty().

    Arguments starting with '?' are parameters; any other argument is a constant.
    """

    predicate: str
    args: tuple[str, ...]
    positive: bool = True

    def ground(self, binding: Mapping[str, str]) -> Fact:
        """The fact this atom names once parameters are bound (the sign is not part of it)."""
        return Fact(
            self.predicate, tuple(binding[a] if a.startswith("?") else a for a in self.args)
        )

    def __str__(self) -> str:
        atom = f"{self.predicate}({', '.join(self.args)})"
        return atom if self.positive else f"not {atom}"


class Parameter(msgspec.Struct, frozen=True):
    name: str  # with its leading '?'
    type: str


class Observable(msgspec.Struct, frozen=True):
    """A predicate the robot observes, such as at(?o - item, ?p - location): `object_index`
    and `place_index` say which argument is which. An object is at one place at a time."""

    predicate: str
    arity: int
    object_index: int
    place_index: int
    object_type: str
    place_type: str

    def fact(self, obj: str, place: str) -> Fact:
        args = ["?"] * self.arity
        args[self.object_index], args[self.place_index] = obj, place
        return Fact(self.predicate, tuple(args))

    def object_of(self, fact: Fact) -> str:
        return fact.args[self.object_index]

    def place_of(self, fact: Fact) -> str:
        return fact.args[self.place_index]

    def key_of(self, fact: Fact) -> str:
        """What makes the predicate functional: the object."""
        return self.object_of(fact)


class TaskBehaviorSpec(msgspec.Struct, frozen=True):
    """alpha = <mu preconditions, xi effects>, plus what running it on a robot takes.

    `nominal_duration_s` is None when the duration is the travel time between the two
    `travel` parameters. `skill_args` binds the skill's arguments to the behavior's
    parameters (`object` -> `?b`, `place` -> `?p`). `cost_function` names a PDDL function that
    the planning problem sets to the nominal duration.
    """

    name: str
    parameters: tuple[Parameter, ...]
    preconditions: tuple[AtomTemplate, ...]
    effects: tuple[AtomTemplate, ...]
    observable: tuple[str, ...]  # predicates of the preconditions the robot can observe
    skill: str
    target: str  # the parameter naming where the robot must be
    skill_args: tuple[tuple[str, str], ...] = ()
    travel: tuple[str, str] | None = None
    nominal_duration_s: float | None = None
    max_duration_s: float | None = None
    cost_function: str | None = None

    @property
    def is_navigation(self) -> bool:
        return self.skill == NAVIGATE

    def bind(self, args: tuple[str, ...]) -> dict[str, str]:
        if len(args) != len(self.parameters):
            raise ValueError(f"{self.name} takes {len(self.parameters)} arguments, got {args}")
        return {p.name: a for p, a in zip(self.parameters, args, strict=True)}

    def target_place(self, args: tuple[str, ...]) -> str:
        return self.bind(args)[self.target]

    def observable_preconditions(self, args: tuple[str, ...]) -> tuple[Fact, ...]:
        binding = self.bind(args)
        return tuple(
            atom.ground(binding)
            for atom in self.preconditions
            if atom.positive and atom.predicate in self.observable
        )

    def ground_effects(self, args: tuple[str, ...]) -> tuple[tuple[Fact, ...], tuple[Fact, ...]]:
        """(added, deleted) facts of this behavior with these arguments."""
        binding = self.bind(args)
        added = tuple(e.ground(binding) for e in self.effects if e.positive)
        deleted = tuple(e.ground(binding) for e in self.effects if not e.positive)
        return added, deleted

    def skill_arguments(self, args: tuple[str, ...]) -> dict[str, str]:
        binding = self.bind(args)
        return {skill_arg: binding[param] for skill_arg, param in self.skill_args}

    def estimate_s(
        self, args: tuple[str, ...], travel_cost_s: Callable[[str, str], float]
    ) -> float:
        """Nominal duration of this behavior with these arguments."""
        if self.travel is not None:
            binding = self.bind(args)
            return travel_cost_s(binding[self.travel[0]], binding[self.travel[1]])
        if self.nominal_duration_s is None:
            raise ValueError(f"{self.name} has neither `travel` nor a nominal duration")
        return self.nominal_duration_s


class ObservationBehaviorSpec(msgspec.Struct, frozen=True):
    """beta = <rho trigger, sigma target, tau result>, plus the skill and time it takes.

    `targets` are the observable predicates it establishes (sigma)."""

    kind: ObservationKind
    targets: tuple[str, ...]
    trigger: str
    result: str
    skill: str
    nominal_duration_s: float
    max_duration_s: float | None = None
