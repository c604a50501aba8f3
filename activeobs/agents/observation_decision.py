"""Observation decision agent: decides *what* to observe (section 3.3.1).

- Algorithm 1, offline, over every planned task sequence: a missing precondition gives a search
  (pi_s), a precondition below the confidence threshold gives a verify (pi_o).
- Algorithm 2, online: a refuted verify gives a search for the same object.
- Algorithm 3, online: a precondition of the remaining plan whose confidence decays below the
  threshold gives a verify.
- On request: a task execution agent whose precondition is missing or stale.

The observation execution agents decide *when*. This agent keeps one observation per target,
withdraws those that other observations made moot, and gives up on an object that repeated full
searches did not find.
"""

from __future__ import annotations

from collections.abc import Mapping

import msgspec

from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain
from activeobs.domain.specs import Observable
from activeobs.knowledge.base import Source
from activeobs.knowledge.decay import DecayModel
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.messages import (
    KnowledgeDelta,
    ObservationAssignment,
    ObservationNeed,
    ObservationOutcome,
    ObservationResult,
    ObservationWithdrawal,
    StaleFact,
    TaskSequence,
)
from activeobs.schemes.base import ObservationScheme

Key = tuple[ObservationKind, Fact]


class ObservationDecisionAgent(Agent):
    def __init__(
        self,
        domain: Domain,
        scheme: ObservationScheme,
        decay: DecayModel,
        *,
        threshold: float,
        locators: Mapping[str, Observable],
        search_passes: int = 3,
        name: str = "observation_decision",
    ) -> None:
        super().__init__(name)
        self._domain = domain
        self._scheme = scheme
        self._view = KnowledgeView(decay, locators)
        self._locators = locators
        self._threshold = threshold
        self._search_passes = search_passes
        self._pending: dict[Key, ObservationGoal] = {}
        self._created_at_s: dict[str, float] = {}
        self._passes: dict[str, int] = {}
        self._steps: tuple[TaskStep, ...] = ()
        self._count = 0

    # --- facts of the domain ------------------------------------------------------------------

    def _object(self, target: Fact) -> str:
        """The object an observation target is about."""
        return self._domain.observables[target.predicate].object_of(target)

    def _sought(self, obj: str) -> Fact:
        """What a search for `obj` establishes: its observable fact, place unknown."""
        locator = self._locators.get(obj)
        if locator is None:
            raise ValueError(f"{obj} is not located by any observable predicate")
        return locator.fact(obj, "?")

    def _key(self, kind: ObservationKind, target: Fact) -> Key:
        if kind is ObservationKind.SEARCH:
            return (kind, self._sought(self._object(target)))
        return (kind, target)

    def on_start(self) -> None:
        self.on_payload(topics.PLAN_SEQUENCE, TaskSequence, self._on_sequence)
        self.on_payload(topics.OBSERVATION_NEED, ObservationNeed, self._on_need)
        self.on_payload(topics.OBSERVATION_OUTCOME, ObservationOutcome, self._on_outcome)
        self.on_payload(topics.KNOWLEDGE_DELTA, KnowledgeDelta, self._on_knowledge)
        self.on_payload(topics.KNOWLEDGE_STALE, StaleFact, self._on_stale)

    def waiting_for(self) -> str:
        if not self._pending:
            return ""
        return "outcomes of " + ", ".join(sorted(g.obs_id for g in self._pending.values()))

    # --- Algorithm 1 --------------------------------------------------------------------------

    def _on_sequence(self, seq: TaskSequence) -> None:
        self._steps = seq.steps
        now = self.now_s()
        for decided in self._scheme.offline_observations(
            seq.steps, self._view, now, self._threshold
        ):
            if decided.fact is not None and decided.kind is ObservationKind.VERIFY:
                target = decided.fact
            elif decided.fact is not None:
                target = self._sought(self._object(decided.fact))
            else:
                assert decided.obj is not None
                target = self._sought(decided.obj)
            self._ensure(
                decided.kind,
                target,
                decided.step,
                blocking=False,
                reason=f"Algorithm 1 over {seq.plan_id}",
            )
        needed = self._needed_targets()
        for key, goal in list(self._pending.items()):
            if key not in needed:
                self._withdraw(key, f"plan {seq.plan_id} no longer needs {goal.target}")
            elif goal.blocking:
                # The step it blocked is gone with the old plan; the new plan's step asks again
                # if it, too, must wait for this observation.
                self._pending[key] = msgspec.structs.replace(goal, blocking=False)
                self.publish(
                    topics.observation_assign(goal.kind),
                    ObservationAssignment(self._pending[key]),
                )

    def _needed_targets(self) -> set[Key]:
        needed: set[Key] = set()
        for step in self._steps:
            for obj in step.missing:
                needed.add((ObservationKind.SEARCH, self._sought(obj)))
            for fact in step.preconditions:
                needed.add(self._key(ObservationKind.VERIFY, fact))
                needed.add(self._key(ObservationKind.SEARCH, fact))
        return needed

    # --- requests from task execution agents --------------------------------------------------

    def _on_need(self, need: ObservationNeed) -> None:
        if need.missing is not None:
            target = self._sought(need.missing)
            self._ensure(
                ObservationKind.SEARCH,
                target,
                need.step,
                blocking=True,
                reason=f"{need.step.behavior} {need.step.step_id} waits: place unknown",
            )
        elif need.fact is not None:
            self._ensure(
                ObservationKind.VERIFY,
                need.fact,
                need.step,
                blocking=True,
                reason=f"{need.step.behavior} {need.step.step_id} waits to verify",
            )

    # --- Algorithms 2 and 3 -------------------------------------------------------------------

    def _on_outcome(self, outcome: ObservationOutcome) -> None:
        key = self._key(outcome.kind, outcome.target)
        goal = self._pending.get(key)
        if goal is None or goal.obs_id != outcome.obs_id:
            return
        result = outcome.result
        if result in (ObservationResult.CONFIRMED, ObservationResult.FOUND):
            del self._pending[key]
            # Found: a later search for it starts counting its passes again.
            self._passes.pop(self._object(goal.target), None)
        elif result is ObservationResult.REFUTED:
            del self._pending[key]
            self._after_refuted(goal, outcome.reason)
        elif result is ObservationResult.UNOBSERVABLE:
            del self._pending[key]
            self.decide(f"act on belief: {goal.target}", outcome.reason)
        elif result is ObservationResult.NOT_FOUND:
            del self._pending[key]
            obj = self._object(goal.target)
            passes = self._passes.get(obj, 0) + 1
            self._passes[obj] = passes
            if passes < self._search_passes:
                self._ensure(
                    ObservationKind.SEARCH,
                    goal.target,
                    None,
                    blocking=goal.blocking,
                    reason=f"pass {passes + 1}: {obj} may have moved meanwhile",
                    for_step=goal.for_step,
                )
            else:
                self.decide(f"give up on {obj}", f"not found in {passes} full searches")
                self.publish(topics.OBSERVATION_EXHAUSTED, outcome)

    def _after_refuted(self, goal: ObservationGoal, reason: str) -> None:
        obj = self._object(goal.target)
        if not self._scheme.searches_after_refuted_verify:
            return
        # The outcome may arrive before the knowledge change it caused: a belief in the very
        # fact that was refuted does not count as knowing where the object is.
        refuted_at = self._domain.observables[goal.target.predicate].place_of(goal.target)
        if self._view.place_of(obj) not in (None, refuted_at):
            return
        self._ensure(
            ObservationKind.SEARCH,
            self._sought(obj),
            None,
            blocking=goal.blocking,
            reason=f"Algorithm 2: verify of {goal.target} refuted ({reason})",
            for_step=goal.for_step,
            last_known=refuted_at,
        )

    def _on_stale(self, stale: StaleFact) -> None:
        if not self._scheme.verifies_on_decay:
            return
        for step in self._steps:
            if stale.fact in step.preconditions:
                self._ensure(
                    ObservationKind.VERIFY,
                    stale.fact,
                    step,
                    blocking=False,
                    reason=f"Algorithm 3: confidence {stale.confidence:.3f} < {self._threshold}",
                )
                return

    def _on_knowledge(self, delta: KnowledgeDelta) -> None:
        self._view.apply(delta)
        for key, goal in list(self._pending.items()):
            obj = self._object(goal.target)
            if goal.kind is ObservationKind.SEARCH:
                place = self._view.place_of(obj)
                if place is not None:
                    self._withdraw(key, f"{obj} is now known at {place}")
                continue
            belief = self._view.belief(goal.target)
            if belief is None:
                self._withdraw(key, f"another observation settled {goal.target}")
                self._after_refuted(goal, "another observation")
            elif (
                belief.source is Source.OBSERVED
                and belief.observed_at_s >= self._created_at_s.get(goal.obs_id, 0.0)
                and goal.obs_id in self._created_at_s
            ):
                self._withdraw(key, f"another observation confirmed {goal.target}")

    # --- bookkeeping --------------------------------------------------------------------------

    def _ensure(
        self,
        kind: ObservationKind,
        target: Fact,
        step: TaskStep | None,
        *,
        blocking: bool,
        reason: str,
        for_step: str | None = None,
        last_known: str | None = None,
    ) -> None:
        key = self._key(kind, target)
        step_id = step.step_id if step is not None else for_step
        existing = self._pending.get(key)
        if existing is not None:
            if blocking and not existing.blocking:
                goal = ObservationGoal(
                    existing.obs_id,
                    kind,
                    existing.target,
                    existing.places,
                    step_id or existing.for_step,
                    True,
                    reason,
                    existing.trust_negatives,
                    existing.fallback,
                )
                self._pending[key] = goal
                self.publish(topics.observation_assign(kind), ObservationAssignment(goal))
            return
        self._count += 1
        obj = self._object(target)
        fallback: tuple[str, ...] = ()
        if kind is ObservationKind.VERIFY:
            places: tuple[str, ...] = (self._domain.observables[target.predicate].place_of(target),)
            target_fact = target
        else:
            tiers = self._domain.search_places(obj, last_known)
            places = tiers[0] if tiers else ()
            fallback = tuple(p for tier in tiers[1:] for p in tier)
            target_fact = self._sought(obj)
        repeated = self._passes.get(obj, 0) > 0
        goal = ObservationGoal(
            f"{kind}-{self._count}",
            kind,
            target_fact,
            places,
            step_id,
            blocking,
            reason,
            trust_negatives=not repeated,
            fallback=fallback,
        )
        self._pending[key] = goal
        self._created_at_s[goal.obs_id] = self.now_s()
        self.decide(f"{kind} {target_fact}", reason)
        self.publish(topics.observation_assign(kind), ObservationAssignment(goal))

    def _withdraw(self, key: Key, reason: str) -> None:
        goal = self._pending.pop(key)
        self.decide(f"withdraw {goal.obs_id}", reason)
        self.publish(
            topics.observation_withdraw(goal.kind), ObservationWithdrawal(goal.obs_id, reason)
        )
