"""Knowledge management agent: owns the knowledge base.

It applies the evidence that execution agents report (scans, task effects), publishes every
change so that replicas stay in step, and flags beliefs whose confidence fell below the
threshold (the input of Algorithm 3). Nobody else writes knowledge.
"""

from __future__ import annotations

from activeobs.domain.facts import Fact
from activeobs.knowledge.base import ChangeKind, KnowledgeBase, KnowledgeChange, Source
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.messages import BeliefChange, KnowledgeDelta, KnowledgeUpdate, StaleFact


class KnowledgeAgent(Agent):
    def __init__(
        self,
        kb: KnowledgeBase,
        *,
        threshold: float,
        watched_objects: tuple[str, ...],
        sighting_confidence: float = 1.0,
        absence_confidence: float = 1.0,
        name: str = "knowledge",
    ) -> None:
        super().__init__(name)
        self._kb = kb
        self._threshold = threshold
        # Negative knowledge is recorded for these objects (the ones the tasks care about);
        # recording the absence of every catalogued book from every scanned place would grow
        # without bound in a real library.
        self._watched = watched_objects
        self._sighting_confidence = sighting_confidence
        self._absence_confidence = absence_confidence

    @property
    def kb(self) -> KnowledgeBase:
        return self._kb

    def on_start(self) -> None:
        self.on_payload(topics.KNOWLEDGE_UPDATE, KnowledgeUpdate, self._on_update)
        self.publish(topics.KNOWLEDGE_DELTA, self._snapshot())

    def on_tick(self, now_s: float) -> None:
        for fact in self._kb.due_crossings(now_s, self._threshold):
            conf = self._kb.confidence(fact, now_s)
            self.publish(topics.KNOWLEDGE_STALE, StaleFact(fact, now_s, conf))

    def _snapshot(self) -> KnowledgeDelta:
        changes: list[BeliefChange] = []
        for belief in self._kb.beliefs():
            changes.append(
                BeliefChange(
                    "asserted",
                    belief.fact,
                    str(belief.source),
                    belief.observed_at_s,
                    belief.initial_confidence,
                    "snapshot",
                )
            )
        for belief in self._kb.negatives():
            changes.append(
                BeliefChange(
                    "denied",
                    belief.fact,
                    str(belief.source),
                    belief.observed_at_s,
                    belief.initial_confidence,
                    "snapshot",
                )
            )
        return KnowledgeDelta(self.now_s(), tuple(changes), snapshot=True)

    def _on_update(self, update: KnowledgeUpdate) -> None:
        t_s = update.t_s
        changes: list[KnowledgeChange] = []
        for fact in update.retracted:
            changes += self._kb.retract(fact, t_s=t_s, reason=update.reason)
        for fact in update.denied:
            changes += self._kb.tell_not(
                fact, t_s=t_s, source=Source.OBSERVED, reason=update.reason
            )
        for fact in update.asserted:
            changes += self._kb.tell(fact, t_s=t_s, source=Source.OBSERVED, reason=update.reason)
        if update.scan is not None:
            changes += self._apply_scan(update)
        if changes:
            self.publish(
                topics.KNOWLEDGE_DELTA,
                KnowledgeDelta(self.now_s(), tuple(self._wire(c) for c in changes)),
            )

    def _apply_scan(self, update: KnowledgeUpdate) -> list[KnowledgeChange]:
        scan = update.scan
        assert scan is not None
        changes: list[KnowledgeChange] = []
        seen_at: dict[str, set[str]] = {}
        for sighting in scan.sightings:
            seen_at.setdefault(sighting.place, set()).add(sighting.book)
            changes += self._kb.tell(
                Fact("on", (sighting.book, sighting.place)),
                t_s=scan.t_s,
                source=Source.OBSERVED,
                confidence=self._sighting_confidence,
                reason=update.reason,
            )
        for place in scan.places_covered:
            seen = seen_at.get(place, set())
            absent = [b for b in self._watched if b not in seen]
            # A book believed on a covered place but not seen there is gone from it.
            for belief in self._kb.beliefs():
                fact = belief.fact
                book = fact.args[0]
                on_place = fact.predicate == "on" and fact.args[1] == place
                if on_place and book not in seen and book not in absent:
                    absent.append(book)
            for book in absent:
                changes += self._kb.tell_not(
                    Fact("on", (book, place)),
                    t_s=scan.t_s,
                    source=Source.OBSERVED,
                    confidence=self._absence_confidence,
                    reason=f"{update.reason}: not seen on covered {place}",
                )
        return changes

    def _wire(self, change: KnowledgeChange) -> BeliefChange:
        confidence = 1.0
        if change.kind in (ChangeKind.ASSERTED, ChangeKind.REFRESHED):
            belief = self._kb.belief(change.fact)
            if belief is not None:
                confidence = belief.initial_confidence
        elif change.kind is ChangeKind.DENIED:
            negative = self._kb.negative(change.fact)
            if negative is not None:
                confidence = negative.initial_confidence
        return BeliefChange(
            str(change.kind), change.fact, str(change.source), change.t_s, confidence, change.reason
        )
