"""What an observation scheme decides. The agents ask their scheme; they are never forked.

A scheme answers four questions:
- which observations to decide offline over a planned sequence (Algorithm 1),
- what to do online after a refuted verify (Algorithm 2) and when confidence decays (Algorithm 3),
- whether an observation may interrupt a running task behavior when the detour is cheap
  (Algorithm 4, made deadline-safe by the scheduler),
- how a task behavior treats its preconditions right before it acts (the gate).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from activeobs.domain.behaviors import ObservationKind, TaskStep
from activeobs.domain.facts import Fact


class Admission(StrEnum):
    """How the scheduler admits an observation into a running task behavior (Algorithm 4)."""

    PAPER = "paper"  # cost below limit - elapsed, never preempted: the paper's rule
    DEADLINE_SAFE = "deadline-safe"  # also the way back and a margin; preempted if late


class PreconditionGate(StrEnum):
    MISSING = "missing"  # act on any believed fact; observe only when it is missing
    CONFIDENT = "confident"  # act only on facts at or above the confidence threshold
    VERIFY = "verify"  # verify the facts right before acting, whatever their confidence


class Confidence:
    """A read-only view of belief that schemes may consult."""

    def believed(self, fact: Fact) -> bool:
        raise NotImplementedError

    def confidence(self, fact: Fact, now_s: float) -> float:
        raise NotImplementedError


@dataclass(frozen=True)
class OfflineObservation:
    """One observation Algorithm 1 decides: a search for `obj` (or for the object of `fact`,
    missing), or a verify of `fact`."""

    kind: ObservationKind
    step: TaskStep
    fact: Fact | None = None
    obj: str | None = None


class ObservationScheme:
    """Base class: the reactive behaviour. Subclasses override what they change."""

    name = "base"
    #: Algorithm 1 over every planned sequence.
    decides_offline = False
    #: Algorithm 2: a refuted verify becomes a search.
    searches_after_refuted_verify = True
    #: Algorithm 3: a fact of the remaining plan whose confidence decays below the threshold is
    #: verified.
    verifies_on_decay = False
    #: Observations may suspend a running navigation when the detour is cheap.
    opportunistic = False
    #: Searches skip places where recent observations say the object is not.
    uses_negative_knowledge = True
    #: Replan as soon as knowledge invalidates the plan, and search for a missing object later,
    #: when the plan reaches it (active). False: hold the plan while the object is missing and
    #: search for it first, as the reactive and accompanying robots of the paper do.
    replans_while_object_missing = False
    #: Knowledge is initialised from ground truth (the oracle only).
    reads_ground_truth = False
    gate = PreconditionGate.MISSING
    #: Overrides of the scenario's scheduling settings (None: the scenario's).
    max_detour_s: float | None = None
    admission: Admission | None = None

    def offline_observations(
        self, steps: tuple[TaskStep, ...], knowledge: Confidence, now_s: float, threshold: float
    ) -> list[OfflineObservation]:
        """Algorithm 1: for each step, a search when a precondition is missing (its object not
        located), a verify when its confidence is below the threshold."""
        decided: list[OfflineObservation] = []
        if not self.decides_offline:
            return decided
        for step in steps:
            for obj in step.missing:
                decided.append(OfflineObservation(ObservationKind.SEARCH, step, obj=obj))
            for fact in step.preconditions:
                if not knowledge.believed(fact):
                    decided.append(OfflineObservation(ObservationKind.SEARCH, step, fact=fact))
                elif knowledge.confidence(fact, now_s) < threshold:
                    decided.append(OfflineObservation(ObservationKind.VERIFY, step, fact=fact))
        return decided
