"""Behavior specifications: what a domain's task and observation behaviors are, as data.

A task behavior spec is one PDDL action seen from the robot's side: its parameters,
preconditions and effects (read from the PDDL), which preconditions the robot can observe, which
skill runs it, how long it should take and how long it may take. An observation behavior spec
describes pi_s (search) or pi_o (verify): the predicate it establishes, when it is triggered and
what it reports. Specs are built by a domain definition (`activeobs.domains`) from its files and
a scenario; nothing here knows about a particular domain.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import msgspec

from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.facts import Fact


class AtomTemplate(msgspec.Struct, frozen=True):
    """A literal over parameters, such as on(?b, ?s) or not hand-empty().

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


class TaskBehaviorSpec(msgspec.Struct, frozen=True):
    """alpha = <mu preconditions, xi effects>, plus what running it on a robot takes.

    `nominal_duration_s` is None when the duration is the travel time between the two
    `travel` parameters. `serves` (navigation behaviors) names the behaviors a trip is made
    for: the trip relies on the observable preconditions of the next such step at its target.
    """

    name: str
    parameters: tuple[Parameter, ...]
    preconditions: tuple[AtomTemplate, ...]
    effects: tuple[AtomTemplate, ...]
    observable: tuple[str, ...]  # predicates of the preconditions the robot can observe
    skill: str
    target: str  # the parameter naming where the robot must be
    travel: tuple[str, str] | None = None
    nominal_duration_s: float | None = None
    max_duration_s: float | None = None
    serves: tuple[str, ...] = ()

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
    """beta = <rho trigger, sigma target, tau result>, plus the skill and time it takes."""

    kind: ObservationKind
    target_predicate: str
    trigger: str
    result: str
    skill: str
    nominal_duration_s: float
    max_duration_s: float | None = None
